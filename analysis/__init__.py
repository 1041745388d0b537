"""railcosim.analysis: the pure models run in-process, without FMI (docs/architecture.md).

The reference solver (the three FMUs' model functions as one ODE, classical RK4
with located mode switches), the linear stability analysis and its checks, the
nonlinear critical-speed runs, and the stand-alone vehicle driver. It imports the
FMUs' model modules (``railcosim.fmus``) and reads plain inputs
(:class:`~railcosim.analysis.inputs.ModelInputs`: the parameter values of each
role); it raises its own errors (:mod:`.errors`) and never imports the
orchestrator, which calls it (``orchestrator/engines/reference_system.py``).
"""
