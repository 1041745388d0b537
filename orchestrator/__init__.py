"""railcosim: the orchestrator (docs/orchestrator.md, "Layout").

Sub-packages: ``cosim`` (the co-simulation master), ``engines`` (reference
solver, libcosim, container FMU), ``study`` (scenarios, runs, sweeps, reproduce,
SSP, stability), ``report`` (result files, scoring, the report), ``cli``.
"""
