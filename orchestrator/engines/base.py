"""The :class:`Engine` protocol: one way to run a built system over a scenario's run.

Every engine takes the same three things and returns the same
:class:`~railcosim.orchestrator.report.results.Result` (docs/orchestrator.md, "Engines"):

``system``
    the :class:`~railcosim.orchestrator.cosim.system.SystemDescription` (FMU files,
    parameters, connections; built from the scenario by
    :func:`~railcosim.orchestrator.study.runner.build_system`, or read from an SSP
    package, ``from_ssp``);
``settings``
    the run settings (:class:`RunSettings`: the scenario, whose end time, step
    policy, decimation and switch locator the engine reads);
``observers``
    called as the run goes: ``on_start``/``on_step`` by railcosim's master, ``on_time(t_s)``
    by the engines that keep their own time (:attr:`EngineEntry.reports_time`).

Bad input raises a :class:`~railcosim.orchestrator.errors.RailcosimError` before the
run; a failure mid-run gives a Result with ``complete = False`` and the error.
The engines are listed in :mod:`.registry`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

from ..cosim.interface_check import fmu_file_problems
from ..cosim.system import SystemDescription
from ..errors import InterfaceError
from ..report.results import Result

#: Rows whose peaks are tracked at every accepted step whatever the decimation.
PEAK_ROWS = tuple(("wheelrail", r) for r in ("Y_L", "Y_R", "F_rail_L", "F_rail_R", "W_L", "W_R"))


class RunSettings(Protocol):
    """What an engine reads of the run's scenario (a
    :class:`~railcosim.orchestrator.study.scenario_spec.Scenario`)."""

    @property
    def name(self) -> str: ...
    @property
    def description(self) -> str: ...
    @property
    def source(self) -> Path | None: ...
    @property
    def t_end_s(self) -> float: ...
    @property
    def decimation(self) -> int: ...
    @property
    def policy(self) -> str: ...
    @property
    def policy_params(self) -> Mapping[str, float]: ...
    @property
    def switch_tolerance_s(self) -> float: ...
    @property
    def max_rejections(self) -> int: ...


class Engine(Protocol):
    """Runs ``system`` with the run ``settings``; see the module docstring."""

    def run(self, system: SystemDescription, settings: RunSettings,
            observers: Sequence[Any] = (), *, from_ssp: bool = False) -> Result: ...


def check_fmu_files(system: SystemDescription) -> None:
    """Raise :class:`InterfaceError` naming every role whose FMU file is missing or
    damaged (before any other check, which would only blame the other FMUs)."""
    problems = fmu_file_problems({role: c.path for role, c in system.components.items()})
    if problems:
        raise InterfaceError(f"{len(problems)} FMU file problem(s):\n  - "
                             + "\n  - ".join(problems))
