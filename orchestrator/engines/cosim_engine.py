"""Engine ``cosim``: railcosim's own co-simulation master (:mod:`..cosim.master`).

The run settings' step policy (or the one given), the switch locator of their
tolerance and rejection limit, a :class:`~railcosim.orchestrator.cosim.observers.Recorder`
of every ``decimation``-th accepted step (the peaks of :data:`.base.PEAK_ROWS` at every
step) beside the caller's observers; an FMU failing mid-run gives a Result with
``complete = False`` and the error, holding everything recorded up to the failure.
docs/orchestrator.md, "Engines".
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .. import interrupt
from ..cosim.master import Master
from ..cosim.observers import Recorder
from ..cosim.step_policies import StepPolicy, SwitchLocator, SwitchLocatorParams, make_policy
from ..cosim.system import SystemDescription
from ..errors import CoSimulationError
from ..report.results import Result, summarize
from .base import PEAK_ROWS, RunSettings, check_fmu_files


def make_scenario_policy(settings: RunSettings) -> StepPolicy:
    """The step policy the run settings name, with their parameters (``*step`` in s)."""
    return make_policy(settings.policy, {f"{k}_s" if k.endswith("step") else k: v
                                         for k, v in settings.policy_params.items()})


class CosimEngine:
    """railcosim's master; ``policy``: this step policy instead of the settings' one."""

    def __init__(self, policy: StepPolicy | None = None) -> None:
        self.policy = policy

    def run(self, system: SystemDescription, settings: RunSettings,
            observers: Sequence[Any] = (), *, from_ssp: bool = False) -> Result:
        check_fmu_files(system)
        policy = self.policy or make_scenario_policy(settings)
        locator = SwitchLocator(SwitchLocatorParams(settings.switch_tolerance_s,
                                                    settings.max_rejections))
        recorder = Recorder(settings.decimation, peak_rows=PEAK_ROWS)
        master = Master(system, policy=policy, locator=locator,
                        observers=[recorder, *observers])
        error: str | None = None
        with interrupt.SigintGuard():
            try:
                master.setup()
                try:
                    master.run(settings.t_end_s)
                except CoSimulationError as exc:
                    error = str(exc)
                if error is None and interrupt.requested():
                    error = interrupt.interrupted_message(master.t_ns / 1e9)
            finally:
                master.close()
        result = Result(scenario=settings, columns=recorder.columns(), stats=master.stats,
                        peaks=recorder.peak_table(), complete=error is None, error=error,
                        interrupted=interrupt.requested(), column_info=recorder.column_info)
        result.summary = summarize(result)
        return result
