"""railcosim.analysis: the pure models run in-process, without FMI (docs/architecture.md).

The reference solver (one ODE system of all states, scipy's stiff solver), the
linear stability analysis and its checks, the nonlinear critical-speed search,
and the stand-alone vehicle driver. It imports the FMUs' model modules
(``railcosim.fmus``); the orchestrator calls it, never the other way round.
"""
