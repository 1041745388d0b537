"""railcosim: the orchestrator (docs/orchestrator.md, "Layout").

Sub-packages: ``cosim`` (the co-simulation master), ``engines`` (the Engine
protocol and registry: the master, the reference solver, libcosim), ``study``
(scenarios, runs, sweeps, reproduce, SSP, stability), ``report`` (result files,
scoring, the report), ``cli``.
"""
