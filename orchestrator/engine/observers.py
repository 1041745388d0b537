"""Observers: they record and report, the master writes nothing.

Every observer may implement ``on_start(master)``, ``on_step(master, t_ns, h_ns)``
(after each accepted step, FMUs at ``t_ns`` after the transfer),
``on_reject(master, rejection)``, ``on_restore(master, t_ns)``,
``on_mode_change(master, changes)`` and ``on_end(master, error)``;
:class:`Observer` provides no-op defaults.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .column_units import TIME_COLUMNS, fmu_columns
from .step_policies import to_s


class Observer:
    """No-op base class."""

    def on_start(self, master: Any) -> None: ...

    def on_step(self, master: Any, t_ns: int, h_ns: int) -> None: ...

    def on_reject(self, master: Any, rejection: Any) -> None: ...

    def on_restore(self, master: Any, t_ns: int) -> None: ...

    def on_mode_change(self, master: Any, changes: Any) -> None: ...

    def on_end(self, master: Any, error: BaseException | None) -> None: ...


class _Chunks:
    """A growable 2-D float or int table stored as fixed-size chunks."""

    def __init__(self, ncols: int, dtype: Any, chunk: int) -> None:
        self.ncols, self.dtype, self.chunk = ncols, dtype, chunk
        self.chunks: list[np.ndarray] = []
        self.n = 0

    def row(self) -> np.ndarray:
        """The next empty row (a view) to be filled by the caller."""
        k, i = divmod(self.n, self.chunk)
        if k == len(self.chunks):
            self.chunks.append(np.empty((self.chunk, self.ncols), dtype=self.dtype))
        self.n += 1
        return self.chunks[k][i]

    def array(self) -> np.ndarray:
        if not self.chunks:
            return np.empty((0, self.ncols), dtype=self.dtype)
        return np.concatenate(self.chunks)[: self.n]


class Recorder(Observer):
    """Records every FMU output at every ``decimation``-th accepted step.

    The initial point, the end point and every step that ends on a contact-mode
    change are always recorded. Memory grows with ``accepted steps / decimation`` only.
    Also keeps the exact running peak of ``|value|`` (and its time) at every
    accepted step for the Real rows in ``peak_rows`` (from the master's buffers
    when the transfer reads them, else one extra get per role and step), so
    those peaks do not depend on the decimation.

    Columns are ``role.row`` for scalars and ``role.row[i]`` (1-based) for vectors.
    """

    def __init__(self, decimation: int = 1, peak_rows: Sequence[tuple[str, str]] = (),
                 chunk: int = 2048) -> None:
        if decimation < 1:
            raise ValueError(f"decimation = {decimation}; allowed >= 1")
        self.decimation = decimation
        self.peak_rows = tuple(peak_rows)
        self._chunk = chunk
        self.real_columns: list[str] = []
        self.int_columns: list[str] = []
        self.peaks: dict[str, tuple[float, float]] = {}  # column -> (|max|, t_s)
        #: column -> (unit, description), from the FMUs' modelDescriptions (on_start)
        self.column_info: dict[str, tuple[str, str]] = {}

    def on_start(self, master: Any) -> None:
        self._blocks: list[tuple[Any, bool]] = []
        real_cols, int_cols = [], []
        for role, inst in master.instances.items():
            for typ, cols in (("Real", real_cols), ("Integer", int_cols),
                              ("Boolean", int_cols)):
                rows = [r for r in inst.output_rows() if r.type == typ]
                if not rows:
                    continue
                self._blocks.append((inst.block([r.name for r in rows], "get"), typ == "Real"))
                for r in rows:
                    if r.vector:
                        cols.extend(f"{role}.{r.name}[{i}]" for i in range(1, len(r.vrs) + 1))
                    else:
                        cols.append(f"{role}.{r.name}")
        self.real_columns = ["t_s", "h_s", *real_cols]
        self.int_columns = int_cols
        self.column_info = dict(TIME_COLUMNS)
        for role, inst in master.instances.items():
            self.column_info.update(fmu_columns(role, inst.md))
        self._reals = _Chunks(len(self.real_columns), np.float64, self._chunk)
        self._ints = _Chunks(len(int_cols), np.int64, self._chunk)
        self._count = 0
        self._last_t = None
        self._last_h = 0
        self._peak_views = []
        self._peak_blocks = []
        extra: dict[str, list[str]] = {}
        for role, row in self.peak_rows:
            try:
                view = master.value(role, row)
            except KeyError:
                inst = master.instances.get(role)
                if inst is not None and row in inst.rows and inst.rows[row].type == "Real":
                    extra.setdefault(role, []).append(row)
                continue
            self._add_peak(role, row, view)
        for role, rows in extra.items():  # rows the transfer does not read: one call per role
            blk = master.instances[role].block(rows, "get")
            self._peak_blocks.append(blk)
            for row in rows:
                self._add_peak(role, row, blk.view(row))
        self._record(master, master.t_ns, 0)
        self._peak(master.t_ns)

    def _add_peak(self, role: str, row: str, view: np.ndarray) -> None:
        names = [f"{role}.{row}[{i}]" for i in range(1, len(view) + 1)]
        self._peak_views.append((view, names, np.zeros(len(view)), np.zeros(len(view))))

    def _record(self, master: Any, t_ns: int, h_ns: int) -> None:
        rr = self._reals.row()
        rr[0], rr[1] = to_s(t_ns), to_s(h_ns)
        ir = self._ints.row() if self.int_columns else None
        pr, pi = 2, 0
        for blk, is_real in self._blocks:
            vals = blk.get()
            if is_real:
                rr[pr:pr + blk.n] = vals
                pr += blk.n
            else:
                ir[pi:pi + blk.n] = vals  # type: ignore[index]
                pi += blk.n
        self._last_t = t_ns

    def _peak(self, t_ns: int) -> None:
        for blk in self._peak_blocks:
            blk.get()
        for view, _names, best, when in self._peak_views:
            a = np.abs(view)
            better = a > best
            if better.any():
                best[better] = a[better]
                when[better] = to_s(t_ns)

    def on_step(self, master: Any, t_ns: int, h_ns: int) -> None:
        self._count += 1
        self._last_h = h_ns
        if self._peak_views:
            self._peak(t_ns)
        if self._count % self.decimation == 0:
            self._record(master, t_ns, h_ns)

    def on_mode_change(self, master: Any, changes: Any) -> None:
        if self._last_t != master.t_ns:
            self._record(master, master.t_ns, self._last_h)

    def on_end(self, master: Any, error: BaseException | None) -> None:
        # the end point of a complete run is always recorded; after an error the
        # FMUs may sit inside a failed step, so the last accepted sample stands
        if error is None and self._last_t != master.t_ns:
            self._record(master, master.t_ns, self._last_h)

    # ------------------------------------------------------------------ results
    @property
    def n_samples(self) -> int:
        return self._reals.n if hasattr(self, "_reals") else 0

    def columns(self) -> dict[str, np.ndarray]:
        """Column name -> 1-D array, time first."""
        out: dict[str, np.ndarray] = {}
        if not hasattr(self, "_reals"):
            return out
        reals = self._reals.array()
        for k, name in enumerate(self.real_columns):
            out[name] = reals[:, k]
        ints = self._ints.array()
        for k, name in enumerate(self.int_columns):
            out[name] = ints[:, k]
        return out

    def peak_table(self) -> dict[str, tuple[float, float]]:
        """Column -> (peak |value|, time [s]) over every accepted step."""
        out = {}
        for _view, names, best, when in getattr(self, "_peak_views", []):
            for n, b, w in zip(names, best, when, strict=True):
                out[n] = (float(b), float(w))
        return out


class Progress(Observer):
    """Calls ``report(t_s, t_end_s, real_time_factor)`` at most every ``every_s`` wall seconds."""

    def __init__(self, t_end_s: float, report: Callable[[float, float, float], None],
                 every_s: float = 0.2) -> None:
        self.t_end_s = t_end_s
        self.report = report
        self.every_s = every_s

    def on_start(self, master: Any) -> None:
        self._wall0 = self._last = _time.perf_counter()
        self._t0 = to_s(master.t_ns)

    def on_step(self, master: Any, t_ns: int, h_ns: int) -> None:
        now = _time.perf_counter()
        if now - self._last >= self.every_s:
            self._last = now
            t = to_s(t_ns)
            self.report(t, self.t_end_s, (t - self._t0) / max(now - self._wall0, 1e-9))

    def on_end(self, master: Any, error: BaseException | None) -> None:
        now = _time.perf_counter()
        t = to_s(master.t_ns)
        self.report(t, self.t_end_s, (t - self._t0) / max(now - self._wall0, 1e-9))


class Log(Observer):
    """Keeps every rejection and restore (for tests and diagnostics)."""

    def __init__(self) -> None:
        self.events: list[tuple[str, Any]] = []

    def on_step(self, master: Any, t_ns: int, h_ns: int) -> None:
        self.events.append(("step", (t_ns, h_ns)))

    def on_reject(self, master: Any, rejection: Any) -> None:
        self.events.append(("reject", rejection))

    def on_restore(self, master: Any, t_ns: int) -> None:
        self.events.append(("restore", t_ns))

    def on_mode_change(self, master: Any, changes: Any) -> None:
        self.events.append(("mode_change", changes))


class ProgressLines(Observer):
    """Calls ``write(line)`` each time the run passes another ``every`` fraction of
    ``t_end_s`` (10 % by default): progress for a log file or a pipe, where a
    progress bar cannot redraw. Works with the master (``on_step``) and with the
    reference engine (``on_time``)."""

    def __init__(self, name: str, t_end_s: float, write: Callable[[str], None],
                 every: float = 0.1) -> None:
        self.name, self.t_end_s, self.write, self.every = name, t_end_s, write, every
        self._next = 1
        self._wall0: float | None = None

    def on_start(self, master: Any) -> None:
        self._wall0 = _time.perf_counter()

    def on_time(self, t_s: float) -> None:
        if self._wall0 is None:
            self._wall0 = _time.perf_counter()
        if self.t_end_s <= 0 or t_s < self._next * self.every * self.t_end_s - 1e-12:
            return
        while t_s >= self._next * self.every * self.t_end_s - 1e-12:
            self._next += 1
        wall = _time.perf_counter() - self._wall0
        self.write(f"{self.name}: t = {t_s:.3f} of {self.t_end_s:.3f} s "
                   f"({100.0 * t_s / self.t_end_s:.0f} %), wall {wall:.1f} s")

    def on_step(self, master: Any, t_ns: int, h_ns: int) -> None:
        self.on_time(to_s(t_ns))
