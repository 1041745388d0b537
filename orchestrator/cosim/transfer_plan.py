"""The transfer plan: in which order the master reads outputs, copies them and sets inputs.

A plan is a sequence of three kinds of operation (no FMU is touched here; the
execution, :mod:`~railcosim.orchestrator.cosim.execution`, compiles a plan into FMI
calls on preallocated buffers):

- :class:`Read`: get ``rows`` of one FMU (one FMI get per value type);
- :class:`Copy`: copy each connection's source values into its target's buffer;
- :class:`Write`: set ``rows`` of one FMU.

The order is derived from the connections and the FMUs' declared direct
feedthrough (``ModelStructure/Outputs``): connection ``c2`` waits for ``c1`` when
``c2``'s source output depends on ``c1``'s target input. A wiring in which such
waits form a cycle closes an algebraic loop across FMU boundaries, which no
fixed-step master (ours, libcosim's, fmpy's container) can transfer
consistently: :func:`algebraic_loops` finds every one and the master refuses to
run, naming the connections (docs/model.md §4.1; docs/orchestrator.md, "One
communication step").
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import InterfaceError
from .connections import Connection

#: ``deps[role][output]``: the inputs of ``role`` that ``output`` depends on at the
#: same instant (:func:`feedthrough_of`)
Feedthrough = Mapping[str, Mapping[str, set[str]]]


@dataclass(frozen=True)
class Read:
    """Get ``rows`` of FMU ``role``."""

    role: str
    rows: tuple[str, ...]


@dataclass(frozen=True)
class Copy:
    """Copy each connection's source output into its target input's buffer."""

    connections: tuple[Connection, ...]


@dataclass(frozen=True)
class Write:
    """Set ``rows`` of FMU ``role`` (from the buffers the copies filled)."""

    role: str
    rows: tuple[str, ...]


Operation = Read | Copy | Write
TransferPlan = tuple[Operation, ...]

_ELEMENT = re.compile(r"^(?P<base>.+)\[\d+\]$")


def _base(name: str) -> str:
    m = _ELEMENT.match(name)
    return m["base"] if m else name


def feedthrough_of(md: Any, rows: Mapping[str, Any]) -> dict[str, set[str]]:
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


def _successors(connections: Sequence[Connection], deps: Feedthrough) -> list[set[int]]:
    """``j in succ[i]``: connection ``j``'s source output depends on ``i``'s target input
    at the same instant, so ``j`` must be read after ``i`` is set."""
    succ: list[set[int]] = [set() for _ in connections]
    for i, c1 in enumerate(connections):
        for j, c2 in enumerate(connections):
            if c1.target == c2.source and c1.input in deps.get(c2.source, {}).get(c2.output, ()):
                succ[i].add(j)
    return succ


def algebraic_loops(connections: Sequence[Connection],
                    deps: Feedthrough) -> list[list[Connection]]:
    """Every algebraic loop of the wiring: the strongly connected sets of connections
    (Tarjan) that lie on a cycle of direct feedthrough, each in connection order.

    ``deps[role][output]`` are the inputs of ``role`` that ``output`` depends on
    (:func:`feedthrough_of`). An empty list means the transfer has a consistent order.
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


def _add(table: dict[str, list[str]], role: str, row: str) -> None:
    rows = table.setdefault(role, [])
    if row not in rows:
        rows.append(row)


def jacobi_plan(connections: Sequence[Connection], roles: Sequence[str]) -> TransferPlan:
    """Jacobi transfer (libcosim's fixed-step algorithm): read every source output as
    the FMUs left it after the step (inputs still those of the previous point), then
    set every input. Direct feedthrough takes one step to act."""
    prio = {r: i for i, r in enumerate(roles)}
    reads: dict[str, list[str]] = {}
    writes: dict[str, list[str]] = {}
    for c in connections:
        _add(reads, c.source, c.output)
        _add(writes, c.target, c.input)
    return (*(Read(r, tuple(reads[r])) for r in sorted(reads, key=prio.__getitem__)),
            Copy(tuple(connections)),
            *(Write(r, tuple(writes[r])) for r in sorted(writes, key=prio.__getitem__)))


def _levels(connections: Sequence[Connection], deps: Feedthrough) -> list[int]:
    """The level of each connection: one more than the deepest it waits for, reads
    then moved later within their slack (:func:`_merge_reads`)."""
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
    return level


def transfer_plan(connections: Sequence[Connection], deps: Feedthrough,
                  roles: Sequence[str]) -> TransferPlan:
    """The dependency-ordered transfer: per level, the reads (each preceded by the
    pending writes of its FMU), the copies; the writes still pending at the end.

    ``deps[role][output]`` are the inputs of ``role`` that ``output`` depends on.
    Raises :class:`InterfaceError` naming the connections of any algebraic loop.
    """
    loops = algebraic_loops(connections, deps)
    if loops:
        raise loop_error(loops)
    prio = {r: i for i, r in enumerate(roles)}
    level = _levels(connections, deps)
    plan: list[Operation] = []
    pending: dict[str, list[str]] = {}
    for L in range(max(level, default=-1) + 1):
        conns = [c for c, lv in zip(connections, level, strict=True) if lv == L]
        read: dict[str, list[str]] = {}
        for c in conns:
            _add(read, c.source, c.output)
        for role in sorted(read, key=prio.__getitem__):
            if pending.get(role):
                plan.append(Write(role, tuple(pending.pop(role))))
            plan.append(Read(role, tuple(read[role])))
        plan.append(Copy(tuple(conns)))
        for c in conns:
            _add(pending, c.target, c.input)
    for role in sorted(pending, key=prio.__getitem__):
        if pending[role]:
            plan.append(Write(role, tuple(pending[role])))
    return tuple(plan)


def widen_reads(plan: Sequence[Operation], wanted: Mapping[str, Sequence[str]],
                same_call: Any) -> TransferPlan:
    """``plan`` with rows others want (an observer's) added to the last read of their role.

    ``wanted[role]``: rows to read at every transfer; a row the plan reads already, a
    role the plan never reads, or a row ``same_call(role, row, read_rows)`` says cannot
    share the last read's FMI call (another value type) is left out. Reading more
    rows in a call changes no value the FMU computes (it evaluates its outputs
    once per change of its inputs); whether a row read there still holds after
    the transfer's later writes is :func:`final_rows`' question.
    """
    plan = list(plan)
    last: dict[str, int] = {}
    read: dict[str, set[str]] = {}
    for k, op in enumerate(plan):
        if isinstance(op, Read):
            last[op.role] = k
            read.setdefault(op.role, set()).update(op.rows)
    for role, rows in wanted.items():
        if role not in last:
            continue
        op = plan[last[role]]
        assert isinstance(op, Read)
        extra = tuple(r for r in dict.fromkeys(rows)
                      if r not in read[role] and same_call(role, r, op.rows))
        plan[last[role]] = Read(role, op.rows + extra)
    return tuple(plan)


def final_rows(plan: Sequence[Operation], deps: Feedthrough) -> set[tuple[str, str]]:
    """The ``(role, row)`` whose value as read by ``plan`` still holds after it: no
    later write of the plan sets an input the row depends on at the same instant
    (``deps``, :func:`feedthrough_of`). A get after the transfer would read the same."""
    final: set[tuple[str, str]] = set()
    for k, op in enumerate(plan):
        if not isinstance(op, Read):
            continue
        later = {r for w in plan[k + 1:] if isinstance(w, Write) and w.role == op.role
                 for r in w.rows}
        role_deps = deps.get(op.role, {})
        final.update((op.role, r) for r in op.rows if not later & role_deps.get(r, set()))
    return final
