"""Observers: they record and report, the master writes nothing.

Every observer may implement ``on_start(master)``, ``on_step(master, t_ns, h_ns)``
(after each accepted step, FMUs at ``t_ns`` after the transfer),
``on_reject(master, rejection)``, ``on_restore(master, t_ns)``,
``on_mode_change(master, changes)`` and ``on_end(master, error)``;
:class:`Observer` provides no-op defaults.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Mapping, Sequence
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


#: the output types the Recorder keeps (Integer and Boolean in the int table)
_RECORDED = ("Real", "Integer", "Boolean")


def _views(final: Any, role: str, rows: list[str]) -> list[np.ndarray] | None:
    """The master's buffers of ``rows`` if every one holds after the transfer, else None."""
    if final is None:
        return None
    try:
        return [final(role, r) for r in rows]
    except KeyError:
        return None


def _merged(pairs: list[tuple[slice, np.ndarray]]) -> list[tuple[slice, np.ndarray]]:
    """Copy pairs ``(destination slice, source view)`` with neighbours joined where
    both the destinations and the sources are adjacent (one copy instead of several)."""
    out: list[tuple[slice, np.ndarray]] = []
    for dst, src in pairs:
        if out:
            d0, s0 = out[-1]
            base = s0.base if s0.base is not None else s0
            if (d0.stop == dst.start and s0.ndim == src.ndim == 1 and s0.dtype == src.dtype
                    and src.base is base and s0.strides == src.strides == (s0.itemsize,)
                    and s0.ctypes.data + s0.nbytes == src.ctypes.data):
                start = (s0.ctypes.data - base.ctypes.data) // s0.itemsize
                joined = base.reshape(-1)[start:start + s0.size + src.size]
                out[-1] = (slice(d0.start, dst.stop), joined)
                continue
        out.append((dst, src))
    return out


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

    def rows_wanted(self, instances: Mapping[str, Any]) -> dict[str, list[str]]:
        """Every output row and the peak rows: the master reads them in its transfer
        where it can (``Master(observers=...)``), so recording costs no FMI call."""
        wanted = {role: [r.name for r in inst.output_rows() if r.type in _RECORDED]
                  for role, inst in instances.items()}
        for role, row in self.peak_rows:
            wanted.setdefault(role, []).append(row)
        return wanted

    def on_start(self, master: Any) -> None:
        #: per FMU and type: a block read at each record, or None (the master's buffers)
        self._blocks: list[Any] = []
        real_pairs: list[tuple[slice, np.ndarray]] = []
        int_pairs: list[tuple[slice, np.ndarray]] = []
        real_cols, int_cols = [], []
        final = getattr(master, "final_value", None)
        for role, inst in master.instances.items():
            for typ in _RECORDED:
                rows = [r for r in inst.output_rows() if r.type == typ]
                if not rows:
                    continue
                cols, pairs = (real_cols, real_pairs) if typ == "Real" else (int_cols, int_pairs)
                views = _views(final, role, [r.name for r in rows])
                if views is None:
                    blk = inst.block([r.name for r in rows], "get")
                    self._blocks.append(blk)
                    views = [blk.view(r.name) for r in rows]
                for r, view in zip(rows, views, strict=True):
                    start = len(cols) + (2 if typ == "Real" else 0)
                    pairs.append((slice(start, start + view.size), view))
                    if r.vector:
                        cols.extend(f"{role}.{r.name}[{i}]" for i in range(1, len(r.vrs) + 1))
                    else:
                        cols.append(f"{role}.{r.name}")
        self._real_pairs, self._int_pairs = _merged(real_pairs), _merged(int_pairs)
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
        self._start_peaks(master)
        self._record(master, master.t_ns, 0)
        self._peak(master.t_ns)

    def _start_peaks(self, master: Any) -> None:
        """The peak rows' sources (the master's buffers, else one get per role and step)
        gathered into one array, so a step's peak update is a few numpy calls."""
        final = getattr(master, "final_value", master.value)
        views: list[np.ndarray] = []
        self._peak_names: list[str] = []
        self._peak_blocks = []
        extra: dict[str, list[str]] = {}
        found: list[tuple[str, str, np.ndarray]] = []
        for role, row in self.peak_rows:
            try:
                found.append((role, row, final(role, row)))
            except KeyError:
                inst = master.instances.get(role)
                if inst is not None and row in inst.rows and inst.rows[row].type == "Real":
                    extra.setdefault(role, []).append(row)
        for role, rows in extra.items():  # rows the transfer does not read: one call per role
            blk = master.instances[role].block(rows, "get")
            self._peak_blocks.append(blk)
            found.extend((role, row, blk.view(row)) for row in rows)
        for role, row, view in found:
            views.append(view)
            self._peak_names.extend(f"{role}.{row}[{i}]" for i in range(1, len(view) + 1))
        self._peak_views = views
        n = len(self._peak_names)
        self._peak_now = np.zeros(n)
        self._peak_best = np.zeros(n)
        self._peak_when = np.zeros(n)
        self._peak_better = np.zeros(n, dtype=bool)

    def _record(self, master: Any, t_ns: int, h_ns: int) -> None:
        for blk in self._blocks:
            blk.get()
        rr = self._reals.row()
        rr[0], rr[1] = to_s(t_ns), to_s(h_ns)
        for dst, src in self._real_pairs:
            rr[dst] = src
        if self.int_columns:
            ir = self._ints.row()
            for dst, src in self._int_pairs:
                ir[dst] = src
        self._last_t = t_ns

    def _peak(self, t_ns: int) -> None:
        if not self._peak_views:
            return
        for blk in self._peak_blocks:
            blk.get()
        now = self._peak_now
        np.concatenate(self._peak_views, out=now)
        np.abs(now, out=now)
        better = np.greater(now, self._peak_best, out=self._peak_better)
        if better.any():
            np.copyto(self._peak_best, now, where=better)
            self._peak_when[better] = to_s(t_ns)

    def on_step(self, master: Any, t_ns: int, h_ns: int) -> None:
        self._count += 1
        self._last_h = h_ns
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
        names = getattr(self, "_peak_names", [])
        return {n: (float(b), float(w)) for n, b, w in
                zip(names, self._peak_best, self._peak_when, strict=True)} if names else {}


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
