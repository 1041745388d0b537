"""The monolithic engine (m): the FMUs' own model code in one process, without FMI.

The floor of every speed figure (benchmarks/bench_engines.py, docs/orchestrator.md
"The floor"). Each FMU's slave class is loaded from the FMU's own resources, as the
railcosim runtime loads it (``resources/slavemodule.txt``), and driven through
its model hooks (docs/interfaces.md; ``fmus/common/slave_base.py``):
``configure``, ``step``, ``update_outputs``, ``update_state_outputs``,
``model_state`` and ``restore_model_state``. Values move between the slaves'
variable arrays (``slave.v``) by direct numpy copies in the order of the
master's transfer plan (:func:`~railcosim.orchestrator.cosim.transfer_plan.transfer_plan`),
and the steps are taken by the master's own algorithm
(:class:`~railcosim.orchestrator.cosim.algorithm.StepAlgorithm`: the same step
policy, mode-change rejection and bisection). What is left out is the FMI
layer (C runtime, fmpy, ctypes) and the slave base's per-call bookkeeping
(value-reference plans, checks, lists): the outputs are brought up to date
exactly when the slave base would (its two staleness flags, mirrored here),
so the model code runs the same arithmetic in the same order as under the
master, and the results are bit-identical to engine (a)'s.

Only the setup is checked (a model failure raises); this is a measuring
instrument, not a host: bad input is for the co-simulation path to refuse.
"""

from __future__ import annotations

import importlib
import sys
import time as _time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from railcosim.orchestrator.cosim.algorithm import StepAlgorithm
from railcosim.orchestrator.cosim.execution import Snapshot, fmi_seconds
from railcosim.orchestrator.cosim.fmu_instance import Row, rows_of
from railcosim.orchestrator.cosim.fmu_unpack import shared_unpack
from railcosim.orchestrator.cosim.manipulators import JacobianParams
from railcosim.orchestrator.cosim.statistics import ModeChange, Rejection, Statistics
from railcosim.orchestrator.cosim.step_policies import (
    PaperPolicy,
    StepPolicy,
    SwitchLocator,
    to_ns,
    to_s,
)
from railcosim.orchestrator.cosim.system import SystemDescription
from railcosim.orchestrator.cosim.transfer_plan import (
    Copy,
    Read,
    Write,
    feedthrough_of,
    transfer_plan,
)
from railcosim.orchestrator.errors import CoSimulationError

_TYPES = {"Real": float, "Integer": int, "Boolean": bool, "String": str}


def load_slave_class(resources: Path) -> type:
    """The slave class of an unpacked FMU, found as the railcosim runtime finds it."""
    name = (resources / "slavemodule.txt").read_text(encoding="utf-8").splitlines()[0].strip()
    if str(resources) not in sys.path:
        sys.path.insert(0, str(resources))
    module = importlib.import_module(name)
    found = [c for c in vars(module).values() if isinstance(c, type)
             and c.__module__ == module.__name__
             and any(b.__name__ == "Fmi2Slave" for b in c.__mro__[1:])]
    if not found:
        raise CoSimulationError(f"{module.__file__}: no Fmi2Slave subclass")
    return max(found, key=lambda c: len(c.__mro__))


def _root(a: np.ndarray) -> np.ndarray:
    while isinstance(a.base, np.ndarray):
        a = a.base
    return a


class DirectModel:
    """One FMU's slave, driven through its model hooks (see the module docstring)."""

    def __init__(self, path: Path, role: str) -> None:
        from fmpy import read_model_description

        self.name = role
        self.md = read_model_description(str(path))
        self.rows: dict[str, Row] = rows_of(self.md)
        folder = shared_unpack(Path(path))
        if folder is None:
            raise CoSimulationError(f"{role}: cannot unpack {path} beside it")
        resources = folder / "resources"
        cls = load_slave_class(resources)
        self.slave = cls(instance_name=role, resources=str(resources), visible=False)
        table = self.slave.VARIABLES
        #: outputs with direct feedthrough, and the inputs they depend on
        self.feedthrough_outputs = {v.name for v in table
                                    if v.causality == "output" and v.depends_on}
        self.feedthrough_inputs = {n for v in table for n in v.depends_on}
        self.v: dict[str, np.ndarray] = self.slave.v
        roots: dict[int, np.ndarray] = {}
        for arr in self.v.values():
            r = _root(arr)
            roots[id(r)] = r
        self._roots = list(roots.values())  # every value the slave holds, once
        # the model state a slave declares in its state block (StateArray fields,
        # fmus/common/slave_memory.py) beside what model_state() returns; a restore
        # bumps the block's restore counter, which drops the slave's Volatile caches,
        # as the runtime's memory snapshot does
        self._block = getattr(self.slave, "_state_block", None)
        self._restores = _restores_slot(self.slave) if self._block is not None else None
        self._state_hook = getattr(self.slave, "update_state_outputs", None)
        self.dirty = self.state_stale = True

    # ------------------------------------------------------------------ setup
    def setup(self, parameters: Mapping[str, Any], start_time: float) -> None:
        """Parameters in, ``configure`` (what initialisation mode does)."""
        self.slave.setup_experiment(start_time, None, None)
        for name, value in parameters.items():
            row = self.rows[name]
            dst = self.v[name]
            dst[...] = np.broadcast_to(np.asarray(value, dtype=_TYPES[row.type]), dst.shape) \
                if row.type != "String" else str(value)
        self.slave.configure()
        self.dirty = self.state_stale = True

    # ------------------------------------------------------------------ outputs
    def ensure(self, feedthrough: bool) -> None:
        """Outputs up to date before a read, as the slave base would make them:
        all of them (``feedthrough``), else only those without direct feedthrough."""
        if feedthrough or self._state_hook is None:
            if self.dirty:
                self.slave.update_outputs()
                self.dirty = self.state_stale = False
        elif self.state_stale and self.dirty:
            self._state_hook()
            self.state_stale = False

    def reads_feedthrough(self, names: Iterable[str]) -> bool:
        return any(n in self.feedthrough_outputs for n in names)

    def output_rows(self) -> list[Row]:
        return [r for r in self.rows.values() if r.causality == "output"]

    def block(self, names: Sequence[str], kind: str = "get") -> _Gather:
        return _Gather(self, tuple(names))

    # ------------------------------------------------------------------ step, state
    def do_step(self, t: float, h: float) -> None:
        try:
            self.slave.step(t, h)
        except Exception as exc:  # the model's own error (e.g. a diverging Vehicle)
            raise CoSimulationError(f"{self.name}: step at t = {t:.9g} s, h = {h:.3g} s "
                                    f"failed: {type(exc).__name__}: {exc}") from exc
        self.dirty = self.state_stale = True

    def get_state(self) -> tuple[list[np.ndarray], dict[str, Any], np.ndarray | None, bool,
                                 bool]:
        block = None if self._block is None else self._block.copy()
        return ([r.copy() for r in self._roots], self.slave.model_state(), block, self.dirty,
                self.state_stale)

    def set_state(self, state: tuple[list[np.ndarray], dict[str, Any], np.ndarray | None, bool,
                                     bool]) -> None:
        values, model, block, self.dirty, self.state_stale = state
        for dst, src in zip(self._roots, values, strict=True):
            dst[...] = src
        if block is not None and self._block is not None:
            self._block[...] = block
            if self._restores is not None:
                self.slave._flags[self._restores] += 1
        self.slave.restore_model_state({k: v.copy() if isinstance(v, np.ndarray) else v
                                        for k, v in model.items()})


def _restores_slot(slave: Any) -> int | None:
    """The slot of the slave's restore counter in its flags (``RESTORES`` of the
    FMU's own packed slave_memory module), or None for a slave without one."""
    for cls in type(slave).__mro__:
        slot = getattr(sys.modules.get(cls.__module__), "RESTORES", None)
        if isinstance(slot, int):
            return slot
    return None


class _Gather:
    """Rows of one model read into one array (the Recorder's view of a ``ValueBlock``)."""

    def __init__(self, model: DirectModel, names: tuple[str, ...]) -> None:
        self.model = model
        self.names = names
        self._rows = [model.v[n].reshape(-1) for n in names]
        self.n = sum(len(r) for r in self._rows)
        self.values = np.empty(self.n, dtype=np.result_type(*self._rows) if self._rows
                               else float)
        self._ft = model.reads_feedthrough(names)
        ends = np.cumsum([0] + [len(r) for r in self._rows])
        self._slices = {n: slice(int(a), int(b)) for n, a, b in
                        zip(names, ends[:-1], ends[1:], strict=True)}

    def view(self, name: str) -> np.ndarray:
        return self.values[self._slices[name]]

    def get(self) -> np.ndarray:
        self.model.ensure(self._ft)
        if self._rows:
            np.concatenate(self._rows, out=self.values)
        return self.values


@dataclass
class _Outcome:
    """The algorithm's reports: time, statistics, the recorder's hooks."""

    engine: MonolithicEngine

    def accepted(self, t_ns: int, h_ns: int) -> None:
        e = self.engine
        e.t_ns = t_ns + h_ns
        e.stats.note_step(to_s(h_ns))
        e.stats.t_reached_s = to_s(e.t_ns)
        for obs in e.observers:
            obs.on_step(e, e.t_ns, h_ns)

    def rejected(self, rejection: Rejection) -> None:
        self.engine.stats.note_rejection(rejection)

    def restored(self, t_ns: int) -> None:
        pass

    def switched(self, changes: list[ModeChange]) -> None:
        e = self.engine
        e.stats.mode_changes.extend(changes)
        if changes:
            for obs in e.observers:
                obs.on_mode_change(e, changes)


class MonolithicEngine:
    """The system's models in one process, stepped by the master's algorithm.

    The observers get ``on_start``, ``on_step``, ``on_mode_change`` and ``on_end``
    (a :class:`~railcosim.orchestrator.cosim.observers.Recorder` works unchanged).
    """

    def __init__(self, system: SystemDescription, *, policy: StepPolicy | None = None,
                 locator: SwitchLocator | None = None, observers: Iterable[Any] = ()) -> None:
        self.system = system
        self.policy = policy or PaperPolicy()
        self.locator = locator or SwitchLocator()
        self.observers = list(observers)
        self.stats = Statistics()
        self.t_ns = 0
        self.instances = {role: DirectModel(c.path, role)
                          for role, c in system.components.items()}
        inst = self.instances
        self.connections = tuple(c for c in system.connections if not c.optional or (
            c.output in inst[c.source].rows and c.input in inst[c.target].rows))
        jac = JacobianParams()
        if jac.contact_role in inst and any(r[2] in inst[jac.vehicle_role].rows and r[2] not in
                                            {c.input for c in self.connections}
                                            for r in jac.rows):
            raise CoSimulationError("monolithic engine: the contact model must provide "
                                    "every contact derivative (no finite-difference manipulator)")
        for role, comp in system.components.items():
            inst[role].setup(comp.parameters, 0.0)
        deps = {role: feedthrough_of(m.md, m.rows) for role, m in inst.items()}
        self._compile(transfer_plan(self.connections, deps, system.roles))
        role, row = system.mode_role, system.mode_row
        self._mode_model = inst[role]
        self.modes = inst[role].v[row]  # live: the slave's mode output
        self.transfer()
        self._order = list(inst.values())
        self._snaps = [Snapshot(slot, []) for slot in range(2)]
        self.error_rows = [self.value(r, q) for r, q in (("vehicle", "y_ws"),
                                                         ("vehicle", "psi_ws"))]
        self.modes_at_t = self.modes.copy()
        self.algorithm = StepAlgorithm(self, self.policy, self.locator, self.modes_at_t,
                                       _Outcome(self))

    def _compile(self, plan: Sequence[Any]) -> None:
        ops: list[Any] = []
        self._read: set[tuple[str, str]] = set()
        for op in plan:
            m = self.instances[op.role] if not isinstance(op, Copy) else None
            if isinstance(op, Read):
                ops.append((m.ensure, m.reads_feedthrough(op.rows)))
                self._read.update((op.role, r) for r in op.rows)
            elif isinstance(op, Write):
                if any(r in m.feedthrough_inputs for r in op.rows):
                    ops.append((self._stale, m))
            else:
                pairs = []
                for c in op.connections:
                    dst = self.instances[c.target].v[c.input].reshape(-1)
                    src = self.instances[c.source].v[c.output].reshape(-1)
                    k = min(len(dst), len(src))
                    pairs.append((dst[:k], src[:k]))
                ops.append((self._copy, pairs))
        self._ops = ops

    @staticmethod
    def _stale(model: DirectModel) -> None:
        model.dirty = True

    @staticmethod
    def _copy(pairs: list[tuple[np.ndarray, np.ndarray]]) -> None:
        for dst, src in pairs:
            dst[...] = src

    # ------------------------------------------------------------------ Stepper
    def transfer(self) -> np.ndarray:
        for fn, arg in self._ops:
            fn(arg)
        self._mode_model.ensure(True)
        return self.modes

    def value(self, role: str, row: str) -> np.ndarray:
        """A row the transfer reads, as the model holds it (KeyError otherwise)."""
        if (role, row) not in self._read:
            raise KeyError((role, row))
        return self.instances[role].v[row].reshape(-1)

    def step(self, t_ns: int, h_ns: int) -> np.ndarray:
        t, h = fmi_seconds(t_ns, h_ns)
        for m in self._order:
            m.do_step(t, h)
        return self.transfer()

    def save(self, slot: int, t_ns: int) -> Snapshot:
        snap = self._snaps[slot]
        snap.states = {m.name: m.get_state() for m in self._order}
        snap.t_ns, snap.valid = t_ns, True
        return snap

    def restore(self, snap: Snapshot) -> None:
        for m in self._order:
            m.set_state(snap.states[m.name])

    def free(self, snap: Snapshot) -> None:
        snap.states, snap.valid = {}, False

    def error_values(self) -> np.ndarray:
        return np.concatenate(self.error_rows)

    # ------------------------------------------------------------------ run
    def run(self, t_end_s: float) -> Statistics:
        """Step to ``t_end_s`` as :meth:`~railcosim.orchestrator.cosim.master.Master.run`."""
        t_end = to_ns(t_end_s)
        self.stats.t_start_s = self.stats.t_reached_s = to_s(self.t_ns)
        for obs in self.observers:
            obs.on_start(self)
        wall0 = _time.perf_counter()
        error: BaseException | None = None
        try:
            while self.t_ns < t_end:
                h = self.policy.propose(self.t_ns, self.modes_at_t)
                self.algorithm.step(self.t_ns, min(h, t_end - self.t_ns))
        except BaseException as exc:
            error = exc
            raise
        finally:
            self.stats.wall_time_s = _time.perf_counter() - wall0
            for obs in self.observers:
                obs.on_end(self, error)
        return self.stats


def run_monolithic_scenario(scenario: Any, system: SystemDescription | None = None) -> Any:
    """Run ``scenario`` as :func:`~railcosim.orchestrator.study.runner.run_scenario`
    runs engine ``cosim`` (same policy, locator, recorder and summary), on the
    monolithic engine; a :class:`~railcosim.orchestrator.report.results.Result`."""
    from railcosim.orchestrator.cosim.observers import Recorder
    from railcosim.orchestrator.cosim.step_policies import SwitchLocatorParams
    from railcosim.orchestrator.engines.base import PEAK_ROWS
    from railcosim.orchestrator.engines.cosim_engine import make_scenario_policy
    from railcosim.orchestrator.report.results import Result, summarize
    from railcosim.orchestrator.study.runner import build_system

    system = system if system is not None else build_system(scenario)
    locator = SwitchLocator(SwitchLocatorParams(scenario.switch_tolerance_s,
                                                scenario.max_rejections))
    recorder = Recorder(scenario.decimation, peak_rows=PEAK_ROWS)
    engine = MonolithicEngine(system, policy=make_scenario_policy(scenario), locator=locator,
                              observers=[recorder])
    error: str | None = None
    try:
        engine.run(scenario.t_end_s)
    except CoSimulationError as exc:
        error = str(exc)
    result = Result(scenario=scenario, columns=recorder.columns(), stats=engine.stats,
                    peaks=recorder.peak_table(), complete=error is None, error=error,
                    column_info=recorder.column_info)
    result.summary = summarize(result)
    return result
