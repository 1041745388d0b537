"""The execution: the FMU instances of a system, their transfer, snapshots and stepping.

:class:`Execution` owns the loaded FMU instances and a transfer plan
(:mod:`~railcosim.orchestrator.cosim.transfer_plan`) compiled into FMI calls on
preallocated buffers (:class:`~.fmu_instance.ValueBlock`): :meth:`Execution.transfer`
moves every connection's values at the current instant and reads the contact
modes, :meth:`Execution.step` steps every FMU over ``[t, t+h]`` and transfers,
:meth:`Execution.save` / :meth:`Execution.restore` / :meth:`Execution.free`
handle snapshots (every FMU's ``fmi2GetFMUstate`` plus copies of the transfer
buffers). It decides nothing: which step to take, and whether to keep it, is the
algorithm's (:mod:`~railcosim.orchestrator.cosim.algorithm`; docs/orchestrator.md,
"One communication step").

Time is integer nanoseconds; seconds only at the FMI call.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from .fmu_instance import FmuInstance, ValueBlock
from .step_policies import NS, to_s
from .system import Component
from .transfer_plan import (
    Copy,
    Operation,
    Read,
    TransferPlan,
    Write,
    feedthrough_of,
    final_rows,
)

#: ``(t_ns, h_ns) -> (t, h)`` in seconds, as passed to ``fmi2DoStep``
StepSeconds = Callable[[int, int], tuple[float, float]]


def fmi_seconds(t_ns: int, h_ns: int) -> tuple[float, float]:
    """railcosim's step in seconds: ``t/1e9`` and ``h/1e9`` (:func:`~.step_policies.to_s`)."""
    return t_ns / NS, h_ns / NS


def libcosim_seconds(t_ns: int, h_ns: int) -> tuple[float, float]:
    """libcosim's step in seconds: the difference of the two time points,
    ``(t+h)/1e9 - t/1e9`` (a few ulp off ``h/1e9``)."""
    t = t_ns / 1e9
    return t, (t_ns + h_ns) / 1e9 - t


def load_instances(components: Mapping[str, Component]) -> tuple[dict[str, FmuInstance],
                                                                    list[str]]:
    """Instantiate every component's FMU; the instances and a problem per one that failed."""
    instances: dict[str, FmuInstance] = {}
    problems: list[str] = []
    for role, comp in components.items():
        if not comp.path.is_file():
            problems.append(f"{role}: FMU file {comp.path} does not exist "
                            f"(run `railcosim build`, or set fmu.{role}.path)")
            continue
        try:
            instances[role] = FmuInstance(comp.path, role)
        except Exception as exc:
            problems.append(f"{role}: cannot load {comp.path}: {exc}")
    return instances, problems


def feedthrough(inst: FmuInstance) -> dict[str, set[str]]:
    """Output row -> input rows it depends on at the same instant (modelDescription)."""
    return feedthrough_of(inst.md, inst.rows)


class Snapshot:
    """Every FMU's state plus copies of the transfer buffers at ``t_ns`` (slot ``slot``)."""

    def __init__(self, slot: int, buffers: Sequence[np.ndarray]) -> None:
        self.slot = slot
        self.states: dict[str, Any] = {}
        self.buffers = [np.empty_like(b) for b in buffers]
        self.t_ns = 0
        self.valid = False


#: one copy of the transfer: ``(destination block, start, source block, start, length)``
Piece = tuple[ValueBlock, int, ValueBlock, int, int]


def merged_pieces(pieces: Sequence[Piece]) -> list[Piece]:
    """``pieces`` with each run that continues the previous one in both blocks (the
    next rows of the same destination and the same source) joined into one copy."""
    out: list[Piece] = []
    for piece in pieces:
        if out:
            dst, d0, src, s0, n = out[-1]
            if piece[0] is dst and piece[2] is src and piece[1] == d0 + n and piece[3] == s0 + n:
                out[-1] = (dst, d0, src, s0, n + piece[4])
                continue
        out.append(piece)
    return out


def _copier(pieces: Sequence[Piece]) -> Callable[[], None]:
    """One :class:`~.transfer_plan.Copy` of the plan: ``dst[...] = src`` for each view
    pair, adjacent rows joined (:func:`merged_pieces`)."""
    pairs = [(dst.values[d0:d0 + n], src.values[s0:s0 + n])
             for dst, d0, src, s0, n in merged_pieces(pieces)]

    def copy() -> None:
        for dst, src in pairs:
            dst[...] = src

    return copy


class Execution:
    """The FMU instances of a system, stepped together and transferred by a plan.

    instances : role -> FMU instance (instantiated, not yet initialised)
    mode : ``(role, row)`` of the Integer contact-mode output
    error_rows : ``(role, row)`` whose transferred values :meth:`error_values` returns
    seconds : the ``fmi2DoStep`` time convention (:func:`fmi_seconds`)
    slots : snapshots kept at once
    """

    def __init__(self, instances: Mapping[str, FmuInstance], *, mode: tuple[str, str],
                 error_rows: Sequence[tuple[str, str]] = (),
                 seconds: StepSeconds = fmi_seconds, slots: int = 2) -> None:
        self.instances = instances
        self.mode = mode
        self.error_rows = tuple(error_rows)
        self.seconds = seconds
        self.slots = slots
        self._order = list(instances.values())
        self._snaps: list[Snapshot] = []

    def initialise(self, parameters: Mapping[str, Mapping[str, Any]], start_ns: int) -> None:
        """Set each role's parameters, enter and leave initialisation at ``start_ns``."""
        for role, params in parameters.items():
            self.instances[role].setup(params, start_time=to_s(start_ns))

    def compile(self, plan: Sequence[Operation], *, modes_in_plan: bool = False,
                mode_extra: Sequence[str] = ()) -> None:
        """Resolve ``plan`` into FMI calls and buffers (frees any snapshot).

        ``modes_in_plan``: the plan's first operation reads the mode row alone and
        :meth:`transfer` returns what it read; otherwise the modes are read after it,
        together with the rows ``mode_extra`` of the mode's FMU (of the mode's type).
        """
        self.free_all()
        self.plan: TransferPlan = tuple(plan)
        ops: list[Callable[[], Any]] = []
        get_blocks: list[ValueBlock] = []
        latest: dict[tuple[str, str], ValueBlock] = {}  # (role, row) -> block of last read
        # resolve the write blocks first (copies write into them)
        writes = {k: (op.role, self.instances[op.role].block(op.rows, "set"))
                  for k, op in enumerate(self.plan) if isinstance(op, Write)}
        for k, op in enumerate(self.plan):
            if isinstance(op, Read):
                blk = self.instances[op.role].block(op.rows, "get")
                get_blocks.append(blk)
                for r in op.rows:
                    latest[(op.role, r)] = blk
                ops.append(blk.get)
            elif isinstance(op, Copy):
                pieces: list[Piece] = []
                for c in op.connections:
                    dst = next(b for kk, (role, b) in writes.items() if kk > k
                               and role == c.target and c.input in b.slices)
                    src = latest[(c.source, c.output)]
                    d, s = dst.slices[c.input], src.slices[c.output]
                    m = min(d.stop - d.start, s.stop - s.start)
                    pieces.append((dst, d.start, src, s.start, m))
                ops.append(_copier(pieces))
            else:
                ops.append(writes[k][1].set)
        self._ops = ops
        self._views = {key: blk.view(key[1]) for key, blk in latest.items()}
        role, row = self.mode
        deps = {r: feedthrough(inst) for r, inst in self.instances.items()}
        #: the rows whose buffers hold after the transfer what a get would read then
        self._final = final_rows(self.plan, deps)
        if modes_in_plan:
            self._mode_block = get_blocks[0]
            self._mode_fresh = True  # transfer() returns the modes read by the plan
        else:
            rows = [row, *(r for r in dict.fromkeys(mode_extra) if r != row)]
            self._mode_block = self.instances[role].block(rows, "get")
            self._mode_fresh = False
            for r in rows:
                self._views[(role, r)] = self._mode_block.view(r)
                self._final.add((role, r))
        self.modes = self._mode_block.view(row)  # a view, refreshed by every transfer
        #: what a snapshot copies: every read buffer and the modes
        self.buffers = [b.values for b in get_blocks] + (
            [] if modes_in_plan else [self._mode_block.values])
        self._snaps = [Snapshot(slot, self.buffers) for slot in range(self.slots)]
        self._err_views = [self._views[r] for r in self.error_rows if r in self._views]

    # ------------------------------------------------------------------ transfer
    def transfer(self) -> np.ndarray:
        """Move every connection's values at the current time; read the modes."""
        for op in self._ops:
            op()
        if self._mode_fresh:
            return self.modes
        return self._mode_block.get()

    def value(self, role: str, row: str) -> np.ndarray:
        """The buffer holding ``role.row`` as last transferred (a view)."""
        return self._views[(role, row)]

    def final_value(self, role: str, row: str) -> np.ndarray:
        """The buffer of ``role.row`` if it holds after the transfer what a get would
        read then (:func:`~.transfer_plan.final_rows`; a view), else KeyError."""
        if (role, row) not in self._final:
            raise KeyError((role, row))
        return self._views[(role, row)]

    def error_values(self) -> np.ndarray:
        """The transferred values of the error rows, concatenated (a copy)."""
        return np.concatenate(self._err_views) if self._err_views else np.zeros(0)

    # ------------------------------------------------------------------ stepping
    def step(self, t_ns: int, h_ns: int) -> np.ndarray:
        """``fmi2DoStep`` every FMU over ``[t, t+h]``, then transfer; the modes."""
        t, h = self.seconds(t_ns, h_ns)
        for inst in self._order:
            inst.do_step(t, h)
        return self.transfer()

    # ------------------------------------------------------------------ snapshots
    def save(self, slot: int, t_ns: int) -> Snapshot:
        """Snapshot every FMU and the buffers at ``t_ns`` into ``slot`` (freeing what
        the slot held)."""
        snap = self._snaps[slot]
        if snap.valid:  # overwrite the slot's states in place where the FMU can
            for inst in self._order:
                snap.states[inst.name] = inst.get_state(into=snap.states[inst.name])
        else:
            for inst in self._order:
                snap.states[inst.name] = inst.get_state()
        for dst, src in zip(snap.buffers, self.buffers, strict=True):
            dst[...] = src
        snap.t_ns = t_ns
        snap.valid = True
        return snap

    def restore(self, snap: Snapshot) -> None:
        """Every FMU and buffer as at ``snap`` (the snapshot stays valid)."""
        t = to_s(snap.t_ns)
        for inst in self._order:
            inst.set_state(snap.states[inst.name], t)
        for dst, src in zip(self.buffers, snap.buffers, strict=True):
            dst[...] = src

    def free(self, snap: Snapshot) -> None:
        """Free the FMU states of ``snap`` (nothing if already free)."""
        if snap.valid:
            for inst in self._order:
                st = snap.states.pop(inst.name, None)
                if st is not None:
                    inst.free_state(st)
            snap.valid = False

    def free_all(self) -> None:
        """Free every snapshot, ignoring FMU errors (teardown)."""
        for snap in self._snaps:
            try:
                self.free(snap)
            except Exception:
                pass
