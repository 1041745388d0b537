"""``run_scenario``: the one entry point from a Scenario to a Result.

It builds the system (default FMUs, or the scenario's ``[fmu.<role>]`` paths),
sets the scenario's values on the FMU parameters :mod:`.parameter_binding` names
(the FMU parameter tables' names), and hands it with the scenario's run settings
and the caller's observers to the engine the run names (the registry,
:mod:`~railcosim.orchestrator.engines.registry`; the scenario's ``[run] engine`` by
default), which returns a :class:`~railcosim.orchestrator.report.results.Result`.
Bad input (scenario, missing FMU, failed interface check, an engine that is not
installed) raises before the run; an FMU failing mid-run gives a Result with
``complete = False`` and the error, holding everything recorded up to the failure.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from fmpy import read_model_description

from railcosim.analysis.reference_solver import ReferenceParams

from ..cosim.step_policies import StepPolicy
from ..cosim.system import DEFAULT_FMU_FILES, SystemDescription, default_system
from ..engines.base import Engine
from ..engines.cosim_engine import CosimEngine
from ..engines.reference_engine import ReferenceEngine
from ..engines.registry import engine_entry, unavailable
from ..errors import RailcosimError
from ..report.results import Result
from .locations import default_fmu_dir
from .parameter_binding import role_values
from .scenario_spec import Scenario


def _parameter_names(path: Path) -> set[str] | None:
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


def run_scenario(scenario: Scenario, *, engine: str | None = None,
                 policy: StepPolicy | None = None, observers: Iterable[Any] = (),
                 fmu_dir: Path | None = None, system: SystemDescription | None = None) -> Result:
    """Run ``scenario`` with ``engine`` (a name of the registry,
    :data:`~railcosim.orchestrator.engines.registry.ENGINES`; default: the scenario's
    ``[run] engine``); see the module docstring.

    ``policy``: the co-simulation master's step policy instead of the scenario's
    (engine ``cosim``). ``system``: run this system instead of :func:`build_system`'s
    (an SSP package's, :func:`~railcosim.orchestrator.exchange.ssp_run.load_ssp_run`); the
    scenario gives the run settings.
    """
    entry = engine_entry(engine or scenario.default_engine)
    problem = unavailable(entry)
    if problem:
        raise RailcosimError(problem)
    run_engine: Engine = entry.engine
    if policy is not None and isinstance(run_engine, CosimEngine):
        run_engine = CosimEngine(policy)
    from_ssp = system is not None
    return run_engine.run(system if from_ssp else build_system(scenario, fmu_dir), scenario,
                          tuple(observers), from_ssp=from_ssp)


def run_reference_scenario(scenario: Scenario, *, fmu_dir: Path | None = None,
                           params: ReferenceParams | None = None,
                           observers: Iterable[Any] = ()) -> Result:
    """Run ``scenario`` with the in-process reference solver (model.md §4.3,
    :class:`~railcosim.orchestrator.engines.reference_engine.ReferenceEngine`).

    The FMU parameters are those the co-simulation would set (:func:`build_system`,
    which needs the built FMUs only to read their parameter names); the dynamics are
    the pure model functions integrated as one ODE. Returns the same
    :class:`Result` (columns named like the co-simulation's recorder). Observers
    with an ``on_time(t_s)`` method are called after every step (progress lines);
    a Ctrl-C stops the run after the current step, as in :func:`run_scenario`.
    """
    return ReferenceEngine(params).run(build_system(scenario, fmu_dir), scenario,
                                       tuple(observers))
