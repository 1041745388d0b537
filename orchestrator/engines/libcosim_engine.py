"""Engine ``libcosim``: a scenario run under libcosim's own master, from its SSP package.

``railcosim run SCENARIO --engine libcosim`` exports the scenario's system as an
SSP package (:func:`~railcosim.orchestrator.exchange.ssp.export_ssp`; an ``.ssp`` given to
``run`` is used as it is), lets libcosim build the execution from that package
alone (``CosimExecution.from_ssp_file``: FMUs, parameter sets, connections),
initialise it and step it at a fixed step with its Jacobi algorithm
(:mod:`~railcosim.orchestrator.engines.libcosim_driver`), records every output of every
FMU at every step, and turns the record into the same
:class:`~railcosim.orchestrator.report.results.Result` and summary as railcosim's own
master (:func:`~railcosim.orchestrator.engines.libcosim_cosim.as_result`).
docs/orchestrator.md, "Engines", and docs/interfaces.md, "Other masters".
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import interrupt
from ..cosim.fmu_instance import FmuInstance
from ..cosim.step_policies import to_ns
from ..cosim.system import SystemDescription
from ..errors import CoSimulationError
from ..exchange.ssp import export_ssp
from ..report.results import Result
from .base import PEAK_ROWS, RunSettings, check_fmu_files
from .libcosim_cosim import as_result, output_columns, row_tables, run_libcosim

#: libcosim's communication step unless the scenario's policy is ``fixed`` [s]
DEFAULT_STEP_S = 0.5e-3


def libcosim_step_s(scenario: RunSettings) -> float:
    """The fixed step libcosim runs ``scenario`` with: the ``fixed`` policy's ``step``,
    else :data:`DEFAULT_STEP_S` (libcosim has no variable-step algorithm)."""
    if scenario.policy == "fixed":
        return float(scenario.policy_params["step"])
    return DEFAULT_STEP_S


def ssp_spec(ssp: Path, system: SystemDescription, scenario: RunSettings,
             columns: list[tuple[str, str, int]]) -> dict[str, Any]:
    """The driver's spec for the package ``ssp`` (value references of ``columns``
    from the modelDescriptions of ``system``, the same FMUs)."""
    tables = row_tables(system)
    step_ns = to_ns(libcosim_step_s(scenario))
    record = [[role, tables[role][row].type, tables[role][row].vrs[i]]
              for role, row, i in columns]
    return {"ssp": str(Path(ssp).resolve()), "step_ns": step_ns,
            "n_steps": int(round(to_ns(scenario.t_end_s) / step_ns)),
            "record_every": 1, "record": record}


def preload_models(system: SystemDescription) -> None:
    """Import each FMU's model package from railcosim's persistent unpacked folder.

    libcosim unpacks the FMUs into folders of its own, beside which numba's cache
    of the compiled kernels is empty: each run would compile them again (measured
    about 35 s for the three FMUs). pythonfmu imports an FMU's model by its module
    name, unique per build, and reuses a module this process has imported already;
    one instance of each FMU created and freed here (``FmuInstance`` unpacks into
    ``build/fmus/.<FMU>.<content hash>/``, where the cache is kept) makes libcosim's
    instances run that module and its cached machine code.
    """
    for role, comp in system.components.items():
        with FmuInstance(Path(comp.path), f"{role}_preload"):
            pass


def run_libcosim_scenario(scenario: RunSettings, system: SystemDescription, *,
                          from_ssp: bool = False, peak_rows: Sequence[tuple[str, str]] = (),
                          python: str | Path | None = None,
                          observers: Sequence[Any] = ()) -> Result:
    """Run ``scenario``'s ``system`` under libcosim (module docstring); ``railcosim run
    --engine libcosim`` and :func:`~railcosim.orchestrator.study.runner.run_scenario`
    with ``engine="libcosim"`` come here (:class:`LibcosimEngine`).

    ``from_ssp``: ``system`` was read from the ``.ssp`` the scenario came from
    (``scenario.source``, :func:`~railcosim.orchestrator.exchange.ssp_run.load_ssp_run`) and
    that package is run as it is; else ``system`` is exported to a temporary one.
    ``peak_rows``: the rows whose peaks the summary takes from every step.
    ``python``: run the driver in that interpreter (it needs only libcosimpy and
    numpy) instead of in this process. ``observers``: those with ``on_time(t_s)``
    (progress) get libcosim's own simulation time as the run goes (in this process).
    """
    tmp = Path(tempfile.mkdtemp(prefix="railcosim_libcosim_"))
    try:
        if from_ssp:
            source = Path(scenario.source) if scenario.source is not None else None
            if source is None or source.suffix.lower() != ".ssp" or not source.is_file():
                raise CoSimulationError("engine 'libcosim' runs an SSP package; the given "
                                        "system has none (scenario.source is not an .ssp)")
            ssp = source
        else:
            ssp = export_ssp(scenario, system, tmp / f"{scenario.name}.ssp")
        columns = output_columns(system)
        spec = ssp_spec(ssp, system, scenario, columns)
        with interrupt.SigintGuard():  # Ctrl-C: stop between libcosim's steps
            if python is None:
                preload_models(system)
            timed = [o.on_time for o in observers if hasattr(o, "on_time")]
            out = run_libcosim(spec, python=python, workdir=tmp,
                               on_time=(lambda t: [f(t) for f in timed]) if timed else None)
            stopped = interrupt.requested()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if len(out["t"]) == 0 and not stopped:
        raise CoSimulationError(f"libcosim: no step completed: {out['error'] or 'no record'}")
    out["step_s"] = libcosim_step_s(scenario)
    result = as_result(scenario, system, out, columns, decimation=max(1, scenario.decimation),
                       peak_rows=peak_rows)
    result.interrupted = stopped
    return result


class LibcosimEngine:
    """libcosim's master on the system's SSP package (:func:`run_libcosim_scenario`);
    ``python``: run the driver in that interpreter instead of in this process."""

    def __init__(self, python: str | Path | None = None) -> None:
        self.python = python

    def run(self, system: SystemDescription, settings: RunSettings,
            observers: Sequence[Any] = (), *, from_ssp: bool = False) -> Result:
        check_fmu_files(system)
        return run_libcosim_scenario(settings, system, from_ssp=from_ssp, peak_rows=PEAK_ROWS,
                                     python=self.python, observers=tuple(observers))
