"""The scenario's three FMUs in libcosim's master, and railcosim's master on the same algorithm.

libcosim's fixed-step algorithm is Jacobi: every FMU is stepped over ``[t, t+h]``
with the inputs transferred after the previous step, then every connected output
is read and copied (:mod:`~railcosim.orchestrator.engines.libcosim_driver`). railcosim's
master runs the same scheme with ``transfer="jacobi"`` and the switch locator off
(:func:`jacobi_master`); both start from the consistent point railcosim's
ordered transfer gives at ``t = 0``, which :func:`libcosim_spec` hands to libcosim
as initial input values. Their histories agree with each other bit for bit, and,
since no algebraic loop crosses an FMU boundary (docs/model.md §4.1), with the rollback
run to the accuracy of the step (docs/interfaces.md, "Other masters: libcosim").
"""

from __future__ import annotations

import json
import subprocess
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import interrupt
from ..cosim.column_units import system_columns
from ..cosim.execution import libcosim_seconds
from ..cosim.fmu_instance import Row, rows_of
from ..cosim.master import Master
from ..cosim.statistics import ModeChange, Statistics
from ..cosim.step_policies import (
    FixedPolicy,
    FixedPolicyParams,
    SwitchLocator,
    SwitchLocatorParams,
    to_ns,
)
from ..cosim.system import SystemDescription
from ..errors import CoSimulationError
from ..report.results import Result, summarize
from . import libcosim_driver

DRIVER = Path(__file__).with_name("libcosim_driver.py")


class LibcosimStepMaster(Master):
    """A master that hands the FMUs libcosim's step sizes: libcosim keeps time in
    integer ns like railcosim, but passes ``fmi2DoStep`` the step as the difference
    of the two time points in seconds, ``(t+h)/1e9 - t/1e9`` (a few ulp off ``h``),
    where railcosim passes ``h/1e9``. With it the Jacobi histories equal libcosim's
    bit for bit; without, they differ by rounding amplified by the unsolved loop."""

    step_seconds = staticmethod(libcosim_seconds)


def jacobi_master(system: SystemDescription, step_s: float = 0.5e-3, *,
                  libcosim_steps: bool = False, **kw: Any) -> Master:
    """railcosim's master configured as libcosim's algorithm: fixed step, Jacobi
    transfer, no rollback (mode changes recorded at the end of the step);
    ``libcosim_steps``: pass the FMUs libcosim's step sizes (:class:`LibcosimStepMaster`)."""
    cls = LibcosimStepMaster if libcosim_steps else Master
    return cls(system, policy=FixedPolicy(FixedPolicyParams(step_s)),
               locator=SwitchLocator(SwitchLocatorParams(locate=False)),
               transfer="jacobi", **kw)


def row_tables(source: Master | SystemDescription) -> dict[str, Mapping[str, Row]]:
    """The variable-table rows of each role: a set-up master's instances', or read
    from the modelDescriptions of a system's FMUs (nothing instantiated)."""
    if isinstance(source, SystemDescription):
        # deferred: fmpy (its import, about 0.4 s, is not for every command's start-up,
        # which reads the engine registry)
        from fmpy import read_model_description

        return {role: rows_of(read_model_description(str(c.path), validate=False))
                for role, c in source.components.items()}
    return {role: inst.rows for role, inst in source.instances.items()}


def column_name(col: tuple[str, str, int], source: Master | SystemDescription
                | Mapping[str, Mapping[str, Row]]) -> str:
    """The recorder's column name of ``(role, row, element)``, e.g. ``wheelrail.Y_L[1]``."""
    tables = source if isinstance(source, Mapping) else row_tables(source)
    role, row, i = col
    return f"{role}.{row}[{i + 1}]" if tables[role][row].vector else f"{role}.{row}"


def libcosim_spec(master: Master, t_end_s: float, columns: Sequence[tuple[str, str, int]],
                  record_every: int = 1) -> dict[str, Any]:
    """The driver's JSON spec from a master after :meth:`Master.setup` (jacobi)."""
    h_ns = master.policy.propose(master.t_ns, master.modes_at_t)
    fmus = []
    for role, comp in master.system.components.items():
        inst = master.instances[role]
        initial: list[list[Any]] = []
        for name, value in comp.parameters.items():
            row = inst.rows[name]
            vals = np.broadcast_to(np.asarray(value, dtype=object), (len(row.vrs),))
            for vr, v in zip(row.vrs, vals, strict=True):
                v = v.item() if hasattr(v, "item") else v
                initial.append([row.type, vr, v])
        for c in master.system.connections:
            if c.target != role:
                continue
            src = master.value(c.source, c.output)
            vrs = inst.rows[c.input].vrs
            for vr, v in zip(vrs, src, strict=False):
                initial.append(["Real", vr, float(v)])
        fmus.append({"role": role, "path": str(Path(comp.path).resolve()), "initial": initial})
    conns = []
    for c in master.system.connections:
        svrs = master.instances[c.source].rows[c.output].vrs
        tvrs = master.instances[c.target].rows[c.input].vrs
        typ = master.instances[c.source].rows[c.output].type
        conns.extend([c.source, s, c.target, t, typ] for s, t in zip(svrs, tvrs, strict=False))
    record = [[role, master.instances[role].rows[row].type,
               master.instances[role].rows[row].vrs[i]] for role, row, i in columns]
    return {"step_ns": h_ns, "n_steps": int(round(to_ns(t_end_s) / h_ns)),
            "record_every": record_every, "fmus": fmus, "connections": conns,
            "record": record}


def run_libcosim(spec: dict[str, Any], python: str | Path | None = None,
                 workdir: Path | None = None, timeout: float = 600.0,
                 on_time: Callable[[float], None] | None = None) -> dict[str, Any]:
    """Run the driver in this process (``python=None``; ``on_time(t_s)``: libcosim's own
    time as it goes, see ``libcosim_driver.run``) or in another interpreter."""
    if python is None:
        return libcosim_driver.run(spec, should_stop=interrupt.requested, on_time=on_time)
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        spec_path, out_path = Path(tmp) / "spec.json", Path(tmp) / "out.npz"
        spec_path.write_text(json.dumps(spec))
        proc = subprocess.run([str(python), str(DRIVER), str(spec_path), str(out_path)],
                              capture_output=True, text=True, timeout=timeout, cwd=tmp)
        if not out_path.is_file():
            raise CoSimulationError(f"libcosim driver under {python} failed "
                                    f"(exit {proc.returncode}): {proc.stderr[-2000:]}")
        with np.load(out_path, allow_pickle=False) as z:
            out = {k: z[k] for k in z.files}
        out["error"] = str(out["error"])
        out["steps"] = int(out["steps"])
        out["stdout"] = proc.stdout
        return out


def output_columns(source: Master | SystemDescription) -> list[tuple[str, str, int]]:
    """``(role, row, element)`` of every Real and Integer output of every FMU."""
    return [(role, r.name, i) for role, rows in row_tables(source).items()
            for r in rows.values() if r.causality == "output"
            and r.type in ("Real", "Integer") for i in range(len(r.vrs))]


def as_result(scenario: Any, source: Master | SystemDescription, out: dict[str, Any],
              columns: Sequence[tuple[str, str, int]], *, decimation: int = 1,
              peak_rows: Sequence[tuple[str, str]] = ()) -> Result:
    """A :class:`~railcosim.orchestrator.report.results.Result` (with its summary) from a
    libcosim or Jacobi record of :func:`output_columns`, so the figures of merit are
    computed exactly as for railcosim's own runs; ``source``: the master that was set
    up, or the system run (its FMUs' modelDescriptions name the columns).

    With a record of every step, the contact-mode changes and the peaks of
    ``peak_rows`` come from every step (as railcosim's :class:`Recorder` keeps them)
    and the columns keep every ``decimation``-th step, each mode change and the end.
    """
    system = source if isinstance(source, SystemDescription) else source.system
    tables = row_tables(source)
    t = np.asarray(out["t"], dtype=float)
    vals = np.asarray(out["values"], dtype=float)
    full: dict[str, np.ndarray] = {}
    for k, c in enumerate(columns):
        col = vals[:, k]
        full[column_name(c, tables)] = (col.astype(np.int64)
                                        if tables[c[0]][c[1]].type == "Integer" else col)
    h = float(out.get("step_s") or (t[1] - t[0] if t.size > 1 else 0.0))
    stats = Statistics(accepted=int(out["steps"]), min_step_s=h, max_step_s=h, t_start_s=0.0,
                       t_reached_s=float(t[-1]) if t.size else 0.0,
                       wall_time_s=float(out["wall_time_s"]))
    keep = np.zeros(t.size, dtype=bool)
    keep[decimation - 1::decimation] = True
    keep[-1:] = True
    role, row = system.mode_role, system.mode_row
    for i in range(4):
        m = full.get(f"{role}.{row}[{i + 1}]")
        if m is None:
            continue
        changed = np.flatnonzero(np.diff(m) != 0) + 1
        keep[changed] = True
        for k in changed:
            stats.mode_changes.append(ModeChange(float(t[k]), float(t[k] - h), i + 1,
                                                 int(m[k - 1]), int(m[k])))
    stats.mode_changes.sort(key=lambda c: c.t_s)
    peaks: dict[str, tuple[float, float]] = {}
    for prole, prow in peak_rows:
        for name, y in full.items():
            if name.startswith(f"{prole}.{prow}[") and y.size:
                k = int(np.argmax(np.abs(y)))
                peaks[name] = (float(abs(y[k])), float(t[k]))
    cols: dict[str, np.ndarray] = {"t_s": t[keep], "h_s": np.full(int(keep.sum()), h)}
    cols.update({name: y[keep] for name, y in full.items()})
    error = str(out.get("error") or "") or None
    result = Result(scenario=scenario, columns=cols, stats=stats, peaks=peaks,
                    complete=error is None, error=error,
                    column_info=system_columns({r: c.path for r, c in
                                                system.components.items()}))
    result.summary = summarize(result)
    return result
