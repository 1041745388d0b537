"""The co-simulation master: transfer, step, reject and locate contact-mode switches.

One communication step from ``t`` to ``t + h`` (ARCHITECTURE.md, "The master";
model.md §4):

1. (done at the end of the previous step) *transfer* at ``t``: read the outputs
   each connection needs, in dependency order, set the inputs; the contact FMU
   (direct feedthrough) is evaluated last and its ``mode`` row read;
2. snapshot every FMU's state (``fmi2GetFMUstate``) and the master's buffers;
3. ``fmi2DoStep`` every FMU over ``[t, t+h]`` (the contact FMU has no continuous
   state; stepping it keeps its clock in step);
4. transfer at ``t + h``. If any wheelset's mode differs from the mode at ``t``,
   reject: restore all FMUs and buffers, bisect ``[t, t+h]`` (midpoints rounded
   to 1 ns) until the switch is bracketed within the locator's tolerance,
   accept up to the left end (sub-steps that keep the old modes are accepted as
   they come), then accept the step across the switch and go on with the new
   modes. Every rejection is recorded.

Time is integer nanoseconds; seconds only at the FMI call.

The transfer order is derived from the connections and the FMUs' declared
direct feedthrough (``ModelStructure/Outputs``): connection ``c2`` waits for
``c1`` when ``c2``'s source output depends on ``c1``'s target input. A wiring in
which such waits form a cycle closes an algebraic loop across FMU boundaries,
which no fixed-step master (ours, libcosim's, fmpy's container) can transfer
consistently: :func:`algebraic_loops` finds every one and the master refuses to
run, naming the connections (model.md §4.1).

Observers (:mod:`~railcosim.orchestrator.observers`) are called with
``on_start(master)``, ``on_step(master, t_ns, h_ns)`` after every accepted step,
``on_reject(master, rejection)``, ``on_restore(master, t_ns)``,
``on_mode_change(master, changes)`` and ``on_end(master, error)``. The master
writes no files.
"""

from __future__ import annotations

import re
import time as _time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from . import interrupt
from .connections import Connection
from .errors import CoSimulationError, InterfaceError
from .fmu_instance import FmuInstance, ValueBlock
from .interface_check import ROLE_EXTRAS, check_parameters, interface_problems, role_interface
from .statistics import ModeChange, Rejection, Statistics
from .step_policies import (
    PaperPolicy,
    StepPolicy,
    SwitchLocator,
    to_ns,
    to_s,
)
from .system import SystemDescription

_ELEMENT = re.compile(r"^(?P<base>.+)\[\d+\]$")


def _base(name: str) -> str:
    m = _ELEMENT.match(name)
    return m["base"] if m else name


def feedthrough_of(md: Any, rows: dict[str, Any]) -> dict[str, set[str]]:
    """Output row -> input rows it depends on at the same instant, from a
    modelDescription ``md`` (fmpy's) and its rows (:func:`~.fmu_instance.rows_of`)."""
    inputs = {n for n, r in rows.items() if r.causality == "input"}
    deps: dict[str, set[str]] = {}
    for unknown in md.outputs:
        row = _base(unknown.variable.name)
        if unknown.dependencies is None:  # FMI 2.0: absent means "all inputs"
            deps.setdefault(row, set()).update(inputs)
        else:
            deps.setdefault(row, set()).update(_base(v.name) for v in unknown.dependencies
                                               if _base(v.name) in inputs)
    return deps


def feedthrough(inst: FmuInstance) -> dict[str, set[str]]:
    """Output row -> input rows it depends on at the same instant (modelDescription)."""
    return feedthrough_of(inst.md, inst.rows)


def _successors(connections: Sequence[Connection],
                deps: dict[str, dict[str, set[str]]]) -> list[set[int]]:
    """``j in succ[i]``: connection ``j``'s source output depends on ``i``'s target input
    at the same instant, so ``j`` must be read after ``i`` is set."""
    succ: list[set[int]] = [set() for _ in connections]
    for i, c1 in enumerate(connections):
        for j, c2 in enumerate(connections):
            if c1.target == c2.source and c1.input in deps.get(c2.source, {}).get(c2.output, ()):
                succ[i].add(j)
    return succ


def algebraic_loops(connections: Sequence[Connection],
                    deps: dict[str, dict[str, set[str]]]) -> list[list[Connection]]:
    """Every algebraic loop of the wiring: the strongly connected sets of connections
    (Tarjan) that lie on a cycle of direct feedthrough, each in connection order.

    ``deps[role][output]`` are the inputs of ``role`` that ``output`` depends on
    (:func:`feedthrough`). An empty list means the transfer has a consistent order.
    """
    succ = _successors(connections, deps)
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    stack: list[int] = []
    on_stack: set[int] = set()
    loops: list[list[int]] = []

    def visit(v: int) -> None:  # recursion depth <= number of connections
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in succ[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in succ[v]:
                loops.append(sorted(comp))

    for v in range(len(connections)):
        if v not in index:
            visit(v)
    return [[connections[i] for i in comp] for comp in sorted(loops)]


def describe_loop(loop: Sequence[Connection]) -> str:
    """One line naming the connections of an algebraic loop."""
    return "; ".join(f"{c.source}.{c.output} -> {c.target}.{c.input}" for c in loop)


def loop_error(loops: Sequence[Sequence[Connection]]) -> InterfaceError:
    """The error for a wiring that closes algebraic loops (one line per loop)."""
    return InterfaceError(
        f"{len(loops)} algebraic loop(s) across FMU boundaries (each output below depends "
        "at the same instant on the input the next connection sets; no fixed-step master "
        "can transfer it consistently, model.md §4.1):\n  - "
        + "\n  - ".join(describe_loop(lp) for lp in loops))


def _merge_reads(connections: Sequence[Connection], preds: list[set[int]],
                 level: list[int]) -> None:
    """Move reads later (within their slack) so each role is read at as few levels as possible.

    A source row may be read at any level from its earliest (``level``, as soon as
    its inputs are set) to one before its earliest consumer; every read of an FMU
    after an input changed makes it recompute its outputs, so fewer read levels
    per FMU mean fewer evaluations. Greedy interval point cover per role.
    """
    n = len(connections)
    if not n:
        return
    top = max(level)
    succs: list[set[int]] = [set() for _ in range(n)]
    for j in range(n):
        for i in preds[j]:
            succs[i].add(j)
    rows: dict[tuple[str, str], list[int]] = {}
    for j, c in enumerate(connections):
        rows.setdefault((c.source, c.output), []).append(j)
    lo = {r: max(level[j] for j in js) for r, js in rows.items()}
    hi = {r: min((level[s] - 1 for j in js for s in succs[j]), default=top)
          for r, js in rows.items()}
    by_role: dict[str, list[tuple[str, str]]] = {}
    for r in rows:
        by_role.setdefault(r[0], []).append(r)
    for role_rows in by_role.values():
        points: list[int] = []
        for r in sorted(role_rows, key=lambda r: (hi[r], lo[r])):
            hit = [p for p in points if lo[r] <= p <= hi[r]]
            p = max(hit) if hit else max(hi[r], lo[r])
            if not hit:
                points.append(p)
            for j in rows[r]:
                level[j] = p


def jacobi_plan(connections: Sequence[Connection],
                roles: Sequence[str]) -> list[tuple[str, str, list[Any]]]:
    """Jacobi transfer (libcosim's fixed-step algorithm): read every source output as
    the FMUs left it after the step (inputs still those of the previous point), then
    set every input. Direct feedthrough takes one step to act."""
    prio = {r: i for i, r in enumerate(roles)}
    reads: dict[str, list[str]] = {}
    writes: dict[str, list[str]] = {}
    for c in connections:
        for table, role, row in ((reads, c.source, c.output), (writes, c.target, c.input)):
            rows = table.setdefault(role, [])
            if row not in rows:
                rows.append(row)
    plan: list[tuple[str, str, list[Any]]] = [("get", r, reads[r])
                                               for r in sorted(reads, key=prio.__getitem__)]
    plan.append(("copy", "", list(connections)))
    plan.extend(("set", r, writes[r]) for r in sorted(writes, key=prio.__getitem__))
    return plan


def transfer_plan(connections: Sequence[Connection], deps: dict[str, dict[str, set[str]]],
                  roles: Sequence[str]) -> list[tuple[str, str, list[Any]]]:
    """Symbolic transfer: ``("get", role, rows)``, ``("copy", "", conns)``, ``("set", role, rows)``.

    ``deps[role][output]`` are the inputs of ``role`` that ``output`` depends on.
    Raises :class:`InterfaceError` naming the connections of any algebraic loop.
    """
    loops = algebraic_loops(connections, deps)
    if loops:
        raise loop_error(loops)
    prio = {r: i for i, r in enumerate(roles)}
    n = len(connections)
    preds: list[set[int]] = [set() for _ in range(n)]
    for i, after in enumerate(_successors(connections, deps)):
        for j in after:
            preds[j].add(i)
    level = [-1] * n

    def lvl(j: int) -> int:
        if level[j] < 0:
            level[j] = 1 + max((lvl(i) for i in preds[j]), default=-1)
        return level[j]

    for j in range(n):
        lvl(j)
    _merge_reads(connections, preds, level)
    plan: list[tuple[str, str, list[Any]]] = []
    pending: dict[str, list[str]] = {}
    for L in range(max(level, default=-1) + 1):
        conns = [c for c, lv in zip(connections, level, strict=True) if lv == L]
        read: dict[str, list[str]] = {}
        for c in conns:
            rows = read.setdefault(c.source, [])
            if c.output not in rows:
                rows.append(c.output)
        for role in sorted(read, key=prio.__getitem__):
            if pending.get(role):
                plan.append(("set", role, pending.pop(role)))
            plan.append(("get", role, read[role]))
        plan.append(("copy", "", conns))
        for c in conns:
            rows = pending.setdefault(c.target, [])
            if c.input not in rows:
                rows.append(c.input)
    for role in sorted(pending, key=prio.__getitem__):
        if pending[role]:
            plan.append(("set", role, pending[role]))
    return plan


def _run_ops(ops: Sequence[tuple[int, Any]]) -> None:
    """Execute transfer-plan operations in order: 0 get a block, 1 copy (destination,
    source) view pairs, 2 set a block."""
    for kind, obj in ops:
        if kind == 0:
            obj.get()
        elif kind == 1:
            for dst, src in obj:
                dst[...] = src
        else:
            obj.set()


@dataclass(frozen=True)
class JacobianParams:
    """Contact derivatives passed to the Vehicle (model.md V-19).

    The Vehicle integrates its stiff creep modes (spin deviation: tau ~ 0.2 ms)
    stably only when it knows how the held contact forces change with its own
    rates. When the contact FMU provides a derivative (a connection into the
    Vehicle's input), that is used; the others the master measures by one-sided
    finite differences of the contact FMU (all wheelsets perturbed at once: each
    wheelset's contact depends on its own kinematics only) and sets them on the
    Vehicle before the step.

    rows : (contact output, contact input, vehicle input, perturbation) per derivative
        [perturbation in the contact input's unit]; rows the FMUs lack are skipped
    every : recompute every ``every`` communication steps (and after any mode change);
        between updates the last derivatives are held (the correction vanishes at
        the start of each step, so stale derivatives only change the stability margin)
    """

    rows: tuple[tuple[str, str, str, float], ...] = (
        ("Fy_ws", "vy_ws", "dFy_dvy_ws", 1.0e-4),
        ("Mz_ws", "dpsi_ws", "dMz_ddpsi_ws", 1.0e-4),
        ("Tspin_ws", "omega_ws", "dTspin_domega_ws", 1.0e-3),
        ("Fy_ws", "y_ws", "dFy_dy_ws", 1.0e-6),
    )
    every: int = 10
    contact_role: str = "wheelrail"
    vehicle_role: str = "vehicle"

    def __post_init__(self) -> None:
        if self.every < 1:
            raise ValueError(f"jacobian every = {self.every}; allowed >= 1")


class _Jacobian:
    """Finite-difference contact derivatives -> Vehicle inputs (see JacobianParams)."""

    def __init__(self, master: Master, params: JacobianParams) -> None:
        self.params = params
        wr = master.instances[params.contact_role]
        ve = master.instances[params.vehicle_role]
        connected = {c.input for c in master.system.connections
                     if c.target == params.vehicle_role}
        # a derivative the contact FMU provides itself (a connection) is not estimated
        rows = [r for r in params.rows if r[0] in wr.rows and r[1] in wr.rows
                and r[2] in ve.rows and wr.rows[r[1]].causality == "input"
                and ve.rows[r[2]].causality == "input" and r[2] not in connected]
        self.rows = rows
        self.active = bool(rows)
        self.count = 0
        self.updates = 0
        self.evaluations = 0
        if not self.active:
            return
        self.inp = wr.block([r[1] for r in rows], "set")
        self.out = wr.block([r[0] for r in rows], "get")
        self.target = ve.block([r[2] for r in rows], "set")
        # the values the transfer set on the contact inputs: the connection sources
        conns = {c.input: c for c in master.system.connections
                 if c.target == params.contact_role}
        self.base_in = []
        for _o, i, _t, _d in rows:
            c = conns[i]
            self.base_in.append(master.value(c.source, c.output))
        self.base_out = [master.value(params.contact_role, o) for o, _i, _t, _d in rows]

    def due(self, mode_changed: bool) -> bool:
        if not self.active:
            return False
        due = mode_changed or self.count % self.params.every == 0
        self.count += 1
        return due

    def update(self) -> None:
        """Perturb each contact rate in turn; set the derivatives on the Vehicle."""
        inp, out, target = self.inp, self.out, self.target
        for k, (_o, i, _t, _d) in enumerate(self.rows):
            inp.view(i)[:] = self.base_in[k][: len(inp.view(i))]
        for k, (o, i, t, d) in enumerate(self.rows):
            view = inp.view(i)
            view += d
            inp.set()
            out.get()
            dst = target.view(t)
            m = min(len(dst), len(self.base_out[k]))
            dst[:m] = (out.view(o)[:m] - self.base_out[k][:m]) / d
            view[:] = self.base_in[k][: len(view)]  # exact: copied back, not d subtracted
            self.evaluations += 1
        inp.set()  # the contact inputs are the transferred values again
        target.set()
        self.updates += 1


class _Snapshot:
    """FMU states plus copies of the master's buffers at one instant."""

    def __init__(self, buffers: Sequence[np.ndarray]) -> None:
        self.states: dict[str, Any] = {}
        self.buffers = [np.empty_like(b) for b in buffers]
        self.t_ns = 0
        self.policy_state: Any = None
        self.valid = False


@dataclass(frozen=True)
class MasterOptions:
    """check_interfaces : check every FMU against its role before running."""

    check_interfaces: bool = True


class Master:
    """Runs a :class:`SystemDescription` with a step policy and a switch locator."""

    def __init__(self, system: SystemDescription, *, policy: StepPolicy | None = None,
                 locator: SwitchLocator | None = None, observers: Iterable[Any] = (),
                 start_time_s: float = 0.0, check_interfaces: bool = True,
                 extras: dict | None = None,
                 error_rows: Sequence[tuple[str, str]] = (("vehicle", "y_ws"),
                                                          ("vehicle", "psi_ws")),
                 jacobian: JacobianParams | None = JacobianParams(),
                 transfer: str = "ordered") -> None:
        if transfer not in ("ordered", "jacobi"):
            raise ValueError(f"master: transfer = {transfer!r}; allowed: 'ordered', 'jacobi'")
        #: ``ordered``: the dependency-ordered transfer with the contact evaluated at the
        #: new point (the default); ``jacobi``: :func:`jacobi_plan` after every step (the
        #: initial point is still transferred in order)
        self.transfer_mode = transfer
        self.system = system
        self.policy = policy or PaperPolicy()
        self.locator = locator or SwitchLocator()
        self.observers = list(observers)
        self._cb = {ev: [getattr(o, ev) for o in self.observers if hasattr(o, ev)]
                    for ev in ("on_start", "on_step", "on_reject", "on_restore",
                               "on_mode_change", "on_end")}
        self.stats = Statistics()
        self.t_ns = to_ns(start_time_s)
        self.t0_ns = self.t_ns
        self.instances: dict[str, FmuInstance] = {}
        self._check = check_interfaces
        self._extras = ROLE_EXTRAS if extras is None else extras
        self._error_rows = tuple(error_rows)
        self._jac_params = jacobian
        self._jac: _Jacobian | None = None
        self._modes_changed = True
        self._set_up = False

    # ------------------------------------------------------------------ setup
    def setup(self) -> None:
        """Load every FMU, check it against its role, set parameters, initialise, transfer."""
        problems: list[str] = []
        for role, comp in self.system.components.items():
            if not comp.path.is_file():
                problems.append(f"{role}: FMU file {comp.path} does not exist "
                                f"(run `railcosim build`, or set fmu.{role}.path)")
                continue
            try:
                inst = FmuInstance(comp.path, role)
            except Exception as exc:
                problems.append(f"{role}: cannot load {comp.path}: {exc}")
                continue
            self.instances[role] = inst
        if not problems:
            # optional connections are made only where both FMUs have the rows
            kept = tuple(c for c in self.system.connections if not c.optional
                         or (c.output in self.instances[c.source].rows
                             and c.input in self.instances[c.target].rows))
            self.system = replace(self.system, connections=kept)
        for role, comp in self.system.components.items():
            inst = self.instances.get(role)
            if inst is None:
                continue
            if self._check:
                req = role_interface(role, self.system.connections, self._extras,
                                     include_optional=True)
                problems.extend(interface_problems(role, str(comp.path), inst.rows, req))
            problems.extend(check_parameters(role, str(comp.path), inst.rows, comp.parameters))
        if problems:
            self.close()
            raise InterfaceError(f"{len(problems)} interface problem(s):\n  - "
                                 + "\n  - ".join(problems))
        loops = algebraic_loops(self.system.connections,
                                {role: feedthrough(inst) for role, inst in self.instances.items()})
        if loops:  # before any FMU is initialised
            self.close()
            raise loop_error(loops)
        try:
            for role, comp in self.system.components.items():
                self.instances[role].setup(comp.parameters, start_time=to_s(self.t_ns))
            self._build_plan()
            self._set_up = True
            self.transfer()
            if self.transfer_mode == "jacobi":
                self._build_plan(jacobi=True)
                self.transfer()
        except Exception:
            self.close()
            raise
        self.modes_at_t = self.modes.copy()

    def _build_plan(self, jacobi: bool = False) -> None:
        deps = {role: feedthrough(inst) for role, inst in self.instances.items()}
        plan = (jacobi_plan(self.system.connections, self.system.roles) if jacobi
                else transfer_plan(self.system.connections, deps, self.system.roles))
        if jacobi:  # the modes as the contact FMU left them, read with the other outputs
            plan.insert(0, ("get", self.system.mode_role, [self.system.mode_row]))
        self.plan = plan
        ops: list[tuple[int, Any]] = []
        get_blocks: list[ValueBlock] = []
        latest: dict[tuple[str, str], np.ndarray] = {}  # (role,row) -> view of last read
        # resolve set blocks first (copies write into them)
        set_blocks: list[tuple[int, str, ValueBlock]] = []
        for k, (kind, role, rows) in enumerate(plan):
            if kind == "set":
                set_blocks.append((k, role, self.instances[role].block(rows, "set")))
        for k, (kind, role, rows) in enumerate(plan):
            if kind == "get":
                blk = self.instances[role].block(rows, "get")
                get_blocks.append(blk)
                for r in rows:
                    latest[(role, r)] = blk.view(r)
                ops.append((0, blk))
            elif kind == "copy":
                pairs = []
                for c in rows:
                    dst_blk = next(b for kk, rr, b in set_blocks
                                   if kk > k and rr == c.target and c.input in b.slices)
                    dst = dst_blk.view(c.input)
                    src = latest[(c.source, c.output)]
                    m = min(len(dst), len(src))
                    pairs.append((dst[:m], src[:m]))
                ops.append((1, pairs))
            else:
                ops.append((2, next(b for kk, _, b in set_blocks if kk == k)))
        self._ops = ops
        self._get_blocks = get_blocks
        self._views = latest
        wr = self.instances[self.system.mode_role]
        if jacobi:
            self._mode_block = get_blocks[0]
            self._mode_fresh = True  # transfer() returns the modes read by the plan
        else:
            self._mode_block = wr.block([self.system.mode_row], "get")
            self._mode_fresh = False
        self.modes = self._mode_block.values  # view, refreshed by every transfer
        self._buffers = [b.values for b in get_blocks] + ([] if jacobi else [self.modes])
        self._snaps = [_Snapshot(self._buffers) for _ in range(2)]
        self._err_views = [latest[r] for r in self._error_rows if r in latest]
        self._order = list(self.instances.values())
        if self._jac_params is not None and {self._jac_params.contact_role,
                                             self._jac_params.vehicle_role} <= set(
                                                 self.instances):
            self._jac = _Jacobian(self, self._jac_params)

    # ------------------------------------------------------------------ primitives
    def transfer(self) -> np.ndarray:
        """Move every connection's values at the current time; read the modes."""
        _run_ops(self._ops)
        if self._mode_fresh:
            return self.modes
        return self._mode_block.get()

    def value(self, role: str, row: str) -> np.ndarray:
        """The master's buffer holding ``role.row`` as last transferred (a view)."""
        return self._views[(role, row)]

    def _do_step(self, t_ns: int, h_ns: int) -> np.ndarray:
        t, h = to_s(t_ns), to_s(h_ns)
        for inst in self._order:
            inst.do_step(t, h)
        return self.transfer()

    def _take(self, slot: int, t_ns: int) -> _Snapshot:
        snap = self._snaps[slot]
        self._free(snap)
        for inst in self._order:
            snap.states[inst.name] = inst.get_state()
        for dst, src in zip(snap.buffers, self._buffers, strict=True):
            dst[...] = src
        snap.t_ns = t_ns
        snap.policy_state = self.policy.get_state()
        snap.valid = True
        return snap

    def _restore(self, snap: _Snapshot) -> None:
        t = to_s(snap.t_ns)
        for inst in self._order:
            inst.set_state(snap.states[inst.name], t)
        for dst, src in zip(self._buffers, snap.buffers, strict=True):
            dst[...] = src
        self.policy.set_state(snap.policy_state)
        for cb in self._cb['on_restore']:
            cb(self, snap.t_ns)

    def _free(self, snap: _Snapshot) -> None:
        if snap.valid:
            for inst in self._order:
                st = snap.states.pop(inst.name, None)
                if st is not None:
                    inst.free_state(st)
            snap.valid = False

    def _accept(self, t_ns: int, h_ns: int) -> None:
        self.t_ns = t_ns + h_ns
        self.stats.note_step(to_s(h_ns))
        self.stats.t_reached_s = to_s(self.t_ns)
        for cb in self._cb['on_step']:
            cb(self, self.t_ns, h_ns)

    def _reject(self, t_ns: int, h_ns: int, reason: str, new_modes: np.ndarray | None) -> None:
        ws: tuple[int, ...] = ()
        if new_modes is not None:
            ws = tuple(int(i) + 1 for i in np.flatnonzero(new_modes != self.modes_at_t))
        rej = Rejection(to_s(t_ns), to_s(h_ns), reason, ws)
        self.stats.rejected += 1
        if reason == "mode":
            self.stats.rejected_mode += 1
        else:
            self.stats.rejected_error += 1
        self.stats.rejections.append(rej)
        for cb in self._cb['on_reject']:
            cb(self, rej)

    def _mode_changed(self, t_left_ns: int, t_ns: int) -> None:
        changed = np.flatnonzero(self.modes != self.modes_at_t)
        changes = [ModeChange(to_s(t_ns), to_s(t_left_ns), int(i) + 1,
                              int(self.modes_at_t[i]), int(self.modes[i])) for i in changed]
        self.stats.mode_changes.extend(changes)
        self.modes_at_t[...] = self.modes
        self._modes_changed = True
        if changes:
            for cb in self._cb['on_mode_change']:
                cb(self, changes)

    # ------------------------------------------------------------------ stepping
    def step(self, h_ns: int) -> int:
        """Advance by at most ``h_ns`` (less when a switch is located); returns the time."""
        t = self.t_ns
        if self._jac is not None and self._jac.due(self._modes_changed):
            self._jac.update()
        self._modes_changed = False
        if self.policy.error_control and h_ns >= 2:
            return self._step_doubling(t, h_ns)
        if not self.locator.params.locate:  # no rollback: accept, note any mode change
            self._do_step(t, h_ns)
            self._accept(t, h_ns)
            if not np.array_equal(self.modes, self.modes_at_t):
                self._mode_changed(t, t + h_ns)
            return self.t_ns
        snap = self._take(0, t)
        self._do_step(t, h_ns)
        if np.array_equal(self.modes, self.modes_at_t):
            self._accept(t, h_ns)
            return self.t_ns
        self._reject(t, h_ns, "mode", self.modes)
        self._locate(snap, t, t + h_ns)
        return self.t_ns

    def _locate(self, snap: _Snapshot, left: int, right: int, at_right: bool = True) -> None:
        """Bisect ``[left, right]`` whose right end has other modes; ``snap`` is at ``left``.

        ``at_right``: the FMUs are at ``right`` (the rejected attempt), else at ``left``.
        """
        tol = self.locator.tolerance_ns
        rejections = 0
        while right - left > tol:
            mid = self.locator.midpoint(left, right)
            if at_right:
                self._restore(snap)
            self._do_step(left, mid - left)
            if np.array_equal(self.modes, self.modes_at_t):
                self._accept(left, mid - left)
                left = mid
                if snap is not self._snaps[0]:
                    self._free(snap)
                snap = self._take(0, left)
                at_right = False
            else:
                rejections += 1
                if rejections > self.locator.params.max_rejections:
                    raise CoSimulationError(
                        f"master: more than {self.locator.params.max_rejections} rejections "
                        f"locating a contact-mode switch near t = {to_s(mid):.9f} s "
                        "(switch_locator.max_rejections)")
                self._reject(left, mid - left, "mode", self.modes)
                right = mid
                at_right = True
        if not at_right:
            self._do_step(left, right - left)
        self._free(snap)
        self._accept(left, right - left)
        self._mode_changed(left, right)

    def _step_doubling(self, t: int, h: int) -> int:
        snap0 = self._take(0, t)
        self._do_step(t, h)
        if not np.array_equal(self.modes, self.modes_at_t):
            self._reject(t, h, "mode", self.modes)
            self._locate(snap0, t, t + h)
            return self.t_ns
        y_full = np.concatenate(self._err_views) if self._err_views else np.zeros(0)
        self._restore(snap0)
        half = h // 2
        self._do_step(t, half)
        if not np.array_equal(self.modes, self.modes_at_t):
            self._reject(t, half, "mode", self.modes)
            self._locate(snap0, t, t + half)
            return self.t_ns
        snap1 = self._take(1, t + half)
        self._do_step(t + half, h - half)
        if not np.array_equal(self.modes, self.modes_at_t):
            # accept the first half as it is, locate the switch in the second
            self._reject(t + half, h - half, "mode", self.modes)
            self._free(snap0)
            self._restore(snap1)
            self._accept(t, half)
            self._locate(snap1, t + half, t + h, at_right=False)
            return self.t_ns
        y_half = np.concatenate(self._err_views) if self._err_views else np.zeros(0)
        p = self.policy.params  # type: ignore[attr-defined]
        scale = p.atol + p.rtol * np.abs(y_half)
        err = float(np.max(np.abs(y_full - y_half) / scale)) if y_half.size else 0.0
        accept, _ = self.policy.judge(err, h)
        if accept:
            self._free(snap0)
            self._free(snap1)
            self._accept(t, h)
            return self.t_ns
        state = self.policy.get_state()  # keep the reduced step across the restore
        self._free(snap1)
        self._restore(snap0)
        self.policy.set_state(state)
        self._free(snap0)
        self._reject(t, h, "error", None)
        return self.t_ns

    def run(self, t_end_s: float) -> Statistics:
        """Step to ``t_end_s``; statistics (also kept on error, then re-raised)."""
        if not self._set_up:
            self.setup()
        t_end = to_ns(t_end_s)
        self.stats.t_start_s = to_s(self.t_ns)
        self.stats.t_reached_s = to_s(self.t_ns)
        for cb in self._cb['on_start']:
            cb(self)
        wall0 = _time.perf_counter()
        error: BaseException | None = None
        try:
            while self.t_ns < t_end and not interrupt.requested():  # Ctrl-C: stop here
                h = self.policy.propose(self.t_ns, self.modes_at_t)
                self.step(min(h, t_end - self.t_ns))
        except BaseException as exc:
            error = exc
            raise
        finally:
            self.stats.wall_time_s = _time.perf_counter() - wall0
            if self._jac is not None:
                self.stats.jacobian_updates = self._jac.updates
            for cb in self._cb['on_end']:
                cb(self, error)
        return self.stats

    # ------------------------------------------------------------------ teardown
    def close(self) -> None:
        """Free saved states, terminate and free every instance (idempotent)."""
        for snap in getattr(self, "_snaps", ()):
            try:
                self._free(snap)
            except Exception:
                pass
        for inst in self.instances.values():
            try:
                inst.close()
            except Exception:
                pass
        self.instances = {}
        self._set_up = False

    def __enter__(self) -> Master:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
