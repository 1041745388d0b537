"""Engine ``reference``: the in-process reference solver (model.md §4.3).

The system's FMU parameters (those the co-simulation would set; the FMUs
themselves are not stepped) go to the pure model functions integrated as one ODE
(:mod:`railcosim.analysis.reference_solver`). It returns the same
:class:`~railcosim.orchestrator.report.results.Result` (columns named like the
co-simulation's recorder). Observers with an ``on_time(t_s)`` method are called
after every step (progress lines); a Ctrl-C stops the run after the current step.
docs/orchestrator.md, "Engines".
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from .. import interrupt
from ..cosim.column_units import system_columns
from ..cosim.statistics import ModeChange, Statistics
from ..cosim.system import SystemDescription
from ..errors import RailcosimError
from ..report.results import Result, summarize
from .base import RunSettings

if TYPE_CHECKING:
    from railcosim.analysis.reference_solver import ReferenceParams


class ReferenceEngine:
    """The reference solver; ``params``: these solver settings instead of those of the
    run settings (``[step] reference_step``, the switch tolerance, the decimation)."""

    def __init__(self, params: ReferenceParams | None = None) -> None:
        self.params = params

    def settings_params(self, settings: RunSettings) -> ReferenceParams:
        """The solver settings a run uses: :attr:`params`, else the run settings'."""
        # deferred: numba and scipy (the model kernels), which the registry's readers (the
        # CLI's start-up, the scenario schema) would pay
        from railcosim.analysis.reference_solver import ReferenceParams

        return self.params or ReferenceParams(
            h=float(settings.policy_params.get("reference_step", 2.5e-4)),
            tolerance=min(settings.switch_tolerance_s, 1e-6),
            record_every=max(1, int(settings.decimation)))

    def run(self, system: SystemDescription, settings: RunSettings,
            observers: Sequence[Any] = (), *, from_ssp: bool = False) -> Result:
        if from_ssp:
            raise RailcosimError("engine 'reference' runs the built-in model; "
                                 "an SSP system runs with engine 'cosim' or 'libcosim'")
        # deferred: numba and scipy (the model kernels), as in settings_params
        from .reference_system import run_reference_system

        params = self.settings_params(settings)
        timers = [o.on_time for o in observers if hasattr(o, "on_time")]

        def progress(t_s: float) -> None:
            for on_time in timers:
                on_time(t_s)
        try:
            with interrupt.SigintGuard():
                ref = run_reference_system(system, settings.t_end_s, params, progress)
        except RailcosimError:
            raise
        except Exception as exc:  # a diverging integration: report, keep nothing silent
            raise RailcosimError(f"reference solver failed: {type(exc).__name__}: {exc}") \
                from exc
        stats = Statistics(accepted=ref.steps, min_step_s=params.h, max_step_s=params.h,
                           t_start_s=0.0, t_reached_s=float(ref.columns["t_s"][-1]),
                           wall_time_s=ref.wall_time_s, loop_iterations=ref.loop_iterations)
        stats.mode_changes.extend(ModeChange(t_s=tc, t_left_s=tc - params.tolerance,
                                             wheelset=ws, old=old, new=new)
                                  for tc, ws, old, new in ref.mode_changes)
        t_reached = float(ref.columns["t_s"][-1])
        stopped = interrupt.requested() and t_reached < settings.t_end_s
        result = Result(scenario=settings, columns=ref.columns, stats=stats, peaks={},
                        complete=not stopped, interrupted=stopped,
                        error=interrupt.interrupted_message(t_reached) if stopped else None,
                        column_info=system_columns({r: c.path for r, c in
                                                    system.components.items()}))
        result.summary = summarize(result)
        return result
