"""railcosim's Jacobi master recorded as libcosim's observer records (tests only).

What the libcosim tests compare against libcosim's own master
(tests/integration/test_libcosim_system.py): the connected outputs and contact
modes (:func:`record_columns`), railcosim's ``libcosim_cosim.jacobi_master``
run while recording its transfer buffers (:func:`run_jacobi`), and a fresh
environment with only libcosimpy and numpy for the driver
(:func:`ensure_libcosim_venv`; docs/interfaces.md, "Other masters: libcosim").
"""

from __future__ import annotations

import importlib.metadata
import subprocess
import venv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from railcosim.orchestrator.cosim.master import Master
from railcosim.orchestrator.errors import CoSimulationError


def record_columns(master: Master) -> list[tuple[str, str, int]]:
    """``(role, row, element)`` of every connected output (the transfer's buffers)
    and of the contact modes: what both masters can record without an extra read."""
    cols: list[tuple[str, str, int]] = []
    seen = set()
    for c in master.system.connections:
        if (c.source, c.output) in seen:
            continue
        seen.add((c.source, c.output))
        n = len(master.instances[c.source].rows[c.output].vrs)
        cols.extend((c.source, c.output, i) for i in range(n))
    role, row = master.system.mode_role, master.system.mode_row
    cols.extend((role, row, i) for i in range(len(master.instances[role].rows[row].vrs)))
    return cols


class _BufferRecorder:
    """Records the master's transfer buffers (what libcosim's observer sees)."""

    def __init__(self, columns: Sequence[tuple[str, str, int]], every: int) -> None:
        self.columns, self.every = list(columns), every
        self.t: list[float] = []
        self.rows: list[np.ndarray] = []
        self.n = 0

    def on_start(self, master: Master) -> None:
        self.views = [(master.modes if (r, w) == (master.system.mode_role,
                                                  master.system.mode_row)
                       else master.value(r, w), i) for r, w, i in self.columns]

    def on_step(self, master: Master, t_ns: int, h_ns: int) -> None:
        self.n += 1
        if self.n % self.every == 0:
            self.t.append(t_ns * 1e-9)
            self.rows.append(np.array([float(v[i]) for v, i in self.views]))


def run_jacobi(master: Master, t_end_s: float, columns: Sequence[tuple[str, str, int]],
               record_every: int = 1) -> dict[str, Any]:
    """Run a set-up :func:`jacobi_master` to ``t_end_s``, recording ``columns``."""
    rec = _BufferRecorder(columns, record_every)
    master.add_observer(rec)
    error = ""
    try:
        master.run(t_end_s)
    except CoSimulationError as exc:
        error = str(exc)
    return {"t": np.asarray(rec.t), "values": np.asarray(rec.rows).reshape(len(rec.rows), -1),
            "steps": master.stats.accepted, "error": error,
            "wall_time_s": master.stats.wall_time_s}


def ensure_libcosim_venv(path: Path) -> Path:
    """A fresh virtual environment at ``path`` with only libcosimpy and numpy (the
    versions of this environment), created once; returns its Python."""

    python = path / "bin" / "python"
    marker = path / "railcosim-ok"
    if marker.is_file() and python.is_file():
        return python
    pins = [f"libcosimpy=={importlib.metadata.version('libcosimpy')}",
            f"numpy=={np.__version__}"]
    venv.EnvBuilder(with_pip=True, clear=True).create(path)
    proc = subprocess.run([str(python), "-m", "pip", "install", "-q", *pins],
                          capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise CoSimulationError(f"cannot install {' '.join(pins)} into {path}: "
                                f"{proc.stderr[-1500:]}")
    marker.write_text(" ".join(pins) + "\n")
    return python
