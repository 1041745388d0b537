"""``run_scenario``: the one entry point from a Scenario to a Result.

It builds the system (default FMUs, or the scenario's ``[fmu.<role>]`` paths),
sets the scenario's values on the FMU parameters :mod:`.parameter_binding` names
(the FMU parameter tables' names), makes the step
policy and switch locator, runs the master with a :class:`Recorder` and the
caller's observers, and returns a :class:`~railcosim.orchestrator.report.results.Result`.
Bad input (scenario, missing FMU, failed interface check) raises before the run;
an FMU failing mid-run gives a Result with ``complete = False`` and the error,
holding everything recorded up to the failure.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .. import interrupt
from ..cosim.interface_check import fmu_file_problems
from ..cosim.master import Master
from ..cosim.observers import Recorder
from ..cosim.step_policies import StepPolicy, SwitchLocator, SwitchLocatorParams, make_policy
from ..cosim.system import DEFAULT_FMU_FILES, SystemDescription, default_system
from ..errors import CoSimulationError, InterfaceError, RailcosimError
from ..report.results import Result, summarize
from .locations import default_fmu_dir
from .parameter_binding import role_values
from .scenario import Scenario

#: Rows whose peaks are tracked at every accepted step whatever the decimation.
PEAK_ROWS = tuple(("wheelrail", r) for r in ("Y_L", "Y_R", "F_rail_L", "F_rail_R", "W_L", "W_R"))


def _parameter_names(path: Path) -> set[str] | None:
    from fmpy import read_model_description

    try:
        md = read_model_description(str(path), validate=False)
    except Exception:
        return None
    return {v.name for v in md.modelVariables if v.causality == "parameter"}


def _beside_scenario(sc: Scenario, name: str, value: Any) -> Any:
    """A ``*_file`` FMU parameter given as a path relative to the scenario file, made
    absolute (the FMU resolves paths against the host's working directory)."""
    if name.endswith("_file") and isinstance(value, str) and value and sc.source is not None:
        p = Path(value)
        if not p.is_absolute() and (Path(sc.source).parent / p).is_file():
            return str((Path(sc.source).parent / p).resolve())
    return value


def build_system(sc: Scenario, fmu_dir: Path | None = None) -> SystemDescription:
    """The system for ``sc``: FMU paths, parameters from the scenario plus its extras."""
    base = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    paths = {role: Path(sc.fmu_paths.get(role, base / DEFAULT_FMU_FILES[role]))
             for role in DEFAULT_FMU_FILES}
    names = {role: _parameter_names(p) for role, p in paths.items() if p.is_file()}
    params = role_values(sc, names)
    for role, extra in sc.fmu_parameters.items():
        params[role].update({k: _beside_scenario(sc, k, v) for k, v in extra.items()})
    return default_system(parameters=params, paths=paths)


def make_scenario_policy(sc: Scenario) -> StepPolicy:
    return make_policy(sc.policy, {f"{k}_s" if k.endswith("step") else k: v
                                   for k, v in sc.policy_params.items()})


def run_scenario(scenario: Scenario, *, policy: StepPolicy | None = None,
                 observers: Iterable[Any] = (), fmu_dir: Path | None = None,
                 system: SystemDescription | None = None) -> Result:
    """Run ``scenario`` by co-simulation; see the module docstring.

    ``system``: run this system instead of :func:`build_system`'s (an SSP package's,
    :func:`~railcosim.orchestrator.exchange.ssp_load.load_ssp_run`); the scenario gives the
    run settings.
    """
    if scenario.engine == "reference":
        if system is not None:
            raise RailcosimError("engine 'reference' runs the built-in model; "
                                 "an SSP system runs with engine 'cosim' or 'libcosim'")
        return run_reference_scenario(scenario, fmu_dir=fmu_dir, observers=observers)
    if scenario.engine not in ("cosim", "libcosim"):
        raise RailcosimError(f"engine {scenario.engine!r}; allowed: 'cosim', 'reference', "
                             "'libcosim'")
    from_ssp = system is not None
    system = system if from_ssp else build_system(scenario, fmu_dir)
    problems = fmu_file_problems({role: c.path for role, c in system.components.items()})
    if problems:  # before any other check, which would only blame the other FMUs
        raise InterfaceError(f"{len(problems)} FMU file problem(s):\n  - "
                             + "\n  - ".join(problems))
    if scenario.engine == "libcosim":
        from ..engines.libcosim_engine import run_libcosim_scenario

        return run_libcosim_scenario(scenario, system, from_ssp=from_ssp, peak_rows=PEAK_ROWS,
                                     observers=tuple(observers))
    policy = policy or make_scenario_policy(scenario)
    locator = SwitchLocator(SwitchLocatorParams(scenario.switch_tolerance_s,
                                                scenario.max_rejections))
    recorder = Recorder(scenario.decimation, peak_rows=PEAK_ROWS)
    master = Master(system, policy=policy, locator=locator, observers=[recorder, *observers])
    error: str | None = None
    with interrupt.SigintGuard():
        try:
            master.setup()
            try:
                master.run(scenario.t_end_s)
            except CoSimulationError as exc:
                error = str(exc)
            if error is None and interrupt.requested():
                error = interrupt.interrupted_message(master.t_ns / 1e9)
        finally:
            master.close()
    result = Result(scenario=scenario, columns=recorder.columns(), stats=master.stats,
                    peaks=recorder.peak_table(), complete=error is None, error=error,
                    interrupted=interrupt.requested(), column_info=recorder.column_info)
    result.summary = summarize(result)
    return result


def run_reference_scenario(scenario: Scenario, *, fmu_dir: Path | None = None,
                           params: Any = None, observers: Iterable[Any] = ()) -> Result:
    """Run ``scenario`` with the in-process reference solver (model.md §4.3).

    The FMU parameters are those the co-simulation would set (:func:`build_system`,
    which needs the built FMUs only to read their parameter names); the dynamics are
    the pure model functions integrated as one ODE. Returns the same
    :class:`Result` (columns named like the co-simulation's recorder). Observers
    with an ``on_time(t_s)`` method are called after every step (progress lines);
    a Ctrl-C stops the run after the current step, as in :func:`run_scenario`.
    """
    from railcosim.analysis.reference_solver import ReferenceParams

    from ..cosim.column_units import system_columns
    from ..cosim.statistics import ModeChange, Statistics
    from ..engines.reference_system import run_reference_system

    system = build_system(scenario, fmu_dir)
    params = params or ReferenceParams(h=float(scenario.policy_params.get("reference_step",
                                                                          2.5e-4)),
                                       tolerance=min(scenario.switch_tolerance_s, 1e-6),
                                       record_every=max(1, int(scenario.decimation)))
    timers = [o.on_time for o in observers if hasattr(o, "on_time")]

    def progress(t_s: float) -> None:
        for on_time in timers:
            on_time(t_s)
    try:
        with interrupt.SigintGuard():
            ref = run_reference_system(system, scenario.t_end_s, params, progress)
    except RailcosimError:
        raise
    except Exception as exc:  # a diverging integration: report, keep nothing silent
        raise RailcosimError(f"reference solver failed: {type(exc).__name__}: {exc}") from exc
    stats = Statistics(accepted=ref.steps, min_step_s=params.h, max_step_s=params.h,
                       t_start_s=0.0, t_reached_s=float(ref.columns["t_s"][-1]),
                       wall_time_s=ref.wall_time_s, loop_iterations=ref.loop_iterations)
    stats.mode_changes.extend(ModeChange(t_s=tc, t_left_s=tc - params.tolerance,
                                         wheelset=ws, old=old, new=new)
                              for tc, ws, old, new in ref.mode_changes)
    t_reached = float(ref.columns["t_s"][-1])
    stopped = interrupt.requested() and t_reached < scenario.t_end_s
    result = Result(scenario=scenario, columns=ref.columns, stats=stats, peaks={},
                    complete=not stopped, interrupted=stopped,
                    error=interrupt.interrupted_message(t_reached) if stopped else None,
                    column_info=system_columns({r: c.path for r, c in
                                                system.components.items()}))
    result.summary = summarize(result)
    return result
