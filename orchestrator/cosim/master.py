"""The co-simulation master: sets a system up, runs the step loop, records what happens.

The master is cut along libcosim's lines (docs/orchestrator.md, "One
communication step"; docs/model.md §4), each part in its own module:

- the transfer plan (:mod:`~railcosim.orchestrator.cosim.transfer_plan`): the order of
  reads, copies and writes from the connections and the FMUs' direct
  feedthrough, and the algebraic-loop check of a wiring;
- the execution (:mod:`~railcosim.orchestrator.cosim.execution`): the FMU instances,
  the compiled transfer, snapshots and stepping;
- the algorithm (:mod:`~railcosim.orchestrator.cosim.algorithm`): step, locate a
  contact-mode switch by bisection, step doubling, with the step policies and
  the switch locator (:mod:`~railcosim.orchestrator.cosim.step_policies`);
- manipulators (:mod:`~railcosim.orchestrator.cosim.manipulators`): the contact
  derivatives estimated for the Vehicle before a step.

This module ties them together: :meth:`Master.setup` loads and checks every FMU,
refuses a looped wiring, initialises and transfers the initial point;
:meth:`Master.run` is the step loop. The master keeps the time, the statistics
and the observers (:mod:`~railcosim.orchestrator.cosim.observers`), which are called with
``on_start(master)``, ``on_step(master, t_ns, h_ns)`` after every accepted step,
``on_reject(master, rejection)``, ``on_restore(master, t_ns)``,
``on_mode_change(master, changes)`` and ``on_end(master, error)``. The master
writes no files.
"""

from __future__ import annotations

import time as _time
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .. import interrupt
from ..errors import InterfaceError
from .algorithm import StepAlgorithm
from .execution import Execution, StepSeconds, feedthrough, fmi_seconds, load_instances
from .fmu_instance import FmuInstance
from .interface_check import (
    ROLE_EXTRAS,
    check_parameters,
    connections_made,
    interface_problems,
    role_interface,
)
from .manipulators import ContactJacobian, JacobianParams, Manipulator
from .statistics import ModeChange, Rejection, Statistics
from .step_policies import PaperPolicy, StepPolicy, SwitchLocator, to_ns, to_s
from .system import SystemDescription
from .transfer_plan import (
    Operation,
    Read,
    TransferPlan,
    algebraic_loops,
    jacobi_plan,
    loop_error,
    transfer_plan,
    widen_reads,
)

#: the contact derivatives estimated by default (those the contact FMU does not give)
DEFAULT_JACOBIAN = JacobianParams()
EVENTS = ("on_start", "on_step", "on_reject", "on_restore", "on_mode_change", "on_end")


class _Record:
    """The master's side of :class:`~.algorithm.StepOutcome`: its time, statistics
    and observers."""

    def __init__(self, master: Master) -> None:
        self.master = master
        self.calls: dict[str, list[Any]] = {ev: [] for ev in EVENTS}
        self.modes_changed = True  # since the last step began (first step: initial modes)

    def add(self, observer: Any) -> None:
        for ev, calls in self.calls.items():
            if hasattr(observer, ev):
                calls.append(getattr(observer, ev))

    def accepted(self, t_ns: int, h_ns: int) -> None:
        m = self.master
        m.t_ns = t_ns + h_ns
        m.stats.note_step(to_s(h_ns))
        m.stats.t_reached_s = to_s(m.t_ns)
        for cb in self.calls["on_step"]:
            cb(m, m.t_ns, h_ns)

    def rejected(self, rejection: Rejection) -> None:
        self.master.stats.note_rejection(rejection)
        for cb in self.calls["on_reject"]:
            cb(self.master, rejection)

    def restored(self, t_ns: int) -> None:
        for cb in self.calls["on_restore"]:
            cb(self.master, t_ns)

    def switched(self, changes: list[ModeChange]) -> None:
        self.master.stats.mode_changes.extend(changes)
        self.modes_changed = True
        if changes:
            for cb in self.calls["on_mode_change"]:
                cb(self.master, changes)


class Master:
    """Runs a :class:`SystemDescription` with a step policy and a switch locator.

    transfer : ``"ordered"``: the dependency-ordered transfer with the contact
        evaluated at the new point (the default); ``"jacobi"``: :func:`jacobi_plan`
        after every step (the initial point is still transferred in order)
    error_rows : the rows step doubling compares (default the wheelset kinematics)
    jacobian : contact derivatives to estimate for the Vehicle (None: none)
    """

    #: the ``fmi2DoStep`` time convention (libcosim's in
    #: :class:`~railcosim.orchestrator.engines.libcosim_cosim.LibcosimStepMaster`)
    step_seconds: StepSeconds = staticmethod(fmi_seconds)

    def __init__(self, system: SystemDescription, *, policy: StepPolicy | None = None,
                 locator: SwitchLocator | None = None, observers: Iterable[Any] = (),
                 start_time_s: float = 0.0, check_interfaces: bool = True,
                 extras: dict | None = None,
                 error_rows: Sequence[tuple[str, str]] = (("vehicle", "y_ws"),
                                                          ("vehicle", "psi_ws")),
                 jacobian: JacobianParams | None = DEFAULT_JACOBIAN,
                 transfer: str = "ordered") -> None:
        if transfer not in ("ordered", "jacobi"):
            raise ValueError(f"master: transfer = {transfer!r}; allowed: 'ordered', 'jacobi'")
        self.transfer_mode = transfer
        self.system = system
        self.policy = policy or PaperPolicy()
        self.locator = locator or SwitchLocator()
        self.observers: list[Any] = []
        self._record = _Record(self)
        for obs in observers:
            self.add_observer(obs)
        self.stats = Statistics()
        self.t_ns = to_ns(start_time_s)
        self.t0_ns = self.t_ns
        self.instances: dict[str, FmuInstance] = {}
        self.execution: Execution | None = None
        self.jacobian: ContactJacobian | None = None
        self.manipulators: list[Manipulator] = []
        self._check = check_interfaces
        self._extras = ROLE_EXTRAS if extras is None else extras
        self._error_rows = tuple(error_rows)
        self._jac_params = jacobian
        self._mode_extra: list[str] = []  # rows read with the modes (observers')
        self._set_up = False

    def add_observer(self, observer: Any) -> None:
        """Call ``observer``'s hooks from now on (also after :meth:`setup`)."""
        self.observers.append(observer)
        self._record.add(observer)

    # ------------------------------------------------------------------ setup
    def setup(self) -> None:
        """Load every FMU, check it against its role, set parameters, initialise, transfer."""
        self.instances, problems = load_instances(self.system.components)
        kept = connections_made(self.system.connections,
                                {role: inst.rows for role, inst in self.instances.items()})
        self.system = replace(self.system, connections=kept)
        problems.extend(self._interface_problems())
        if problems:
            self.close()
            raise InterfaceError(f"{len(problems)} interface problem(s):\n  - "
                                 + "\n  - ".join(problems))
        deps = {role: feedthrough(inst) for role, inst in self.instances.items()}
        loops = algebraic_loops(self.system.connections, deps)
        if loops:  # before any FMU is initialised
            self.close()
            raise loop_error(loops)
        sys_ = self.system
        self.execution = Execution(self.instances, mode=(sys_.mode_role, sys_.mode_row),
                                   error_rows=self._error_rows, seconds=self.step_seconds)
        try:
            self.execution.initialise({r: c.parameters for r, c in sys_.components.items()},
                                      self.t_ns)
            plan = transfer_plan(sys_.connections, deps, sys_.roles)
            wanted = self._rows_wanted()
            if self.transfer_mode == "ordered":  # observers read the transfer's buffers
                plan = widen_reads(plan, wanted, self._same_call)
            mode_role = self.instances[sys_.mode_role]
            self._mode_extra = [r for r in wanted.get(sys_.mode_role, ()) if r in
                                mode_role.rows and mode_role.rows[r].type
                                == mode_role.rows[sys_.mode_row].type]
            self._compile(plan)
            self._set_up = True
            self.transfer()
            if self.transfer_mode == "jacobi":  # the modes as the contact FMU left them
                self._compile((Read(sys_.mode_role, (sys_.mode_row,)),
                               *jacobi_plan(sys_.connections, sys_.roles)), modes_in_plan=True)
                self.transfer()
        except Exception:
            self.close()
            raise
        self.modes_at_t = self.modes.copy()
        self.algorithm = StepAlgorithm(self.execution, self.policy, self.locator,
                                       self.modes_at_t, self._record)

    def _interface_problems(self) -> list[str]:
        problems: list[str] = []
        for role, comp in self.system.components.items():
            inst = self.instances.get(role)
            if inst is None:
                continue
            if self._check:
                req = role_interface(role, self.system.connections, self._extras,
                                     include_optional=True)
                problems.extend(interface_problems(role, str(comp.path), inst.rows, req))
            problems.extend(check_parameters(role, str(comp.path), inst.rows, comp.parameters))
        return problems

    def _rows_wanted(self) -> dict[str, list[str]]:
        """The rows the observers read at every step (their ``rows_wanted(instances)``)."""
        wanted: dict[str, list[str]] = {}
        for obs in self.observers:
            if hasattr(obs, "rows_wanted"):
                for role, rows in obs.rows_wanted(self.instances).items():
                    wanted.setdefault(role, []).extend(rows)
        return wanted

    def _same_call(self, role: str, row: str, read_rows: Sequence[str]) -> bool:
        """``role.row`` can be read in one FMI call with ``read_rows`` (same type)."""
        rows = self.instances[role].rows
        return row in rows and all(rows[r].type == rows[row].type for r in read_rows)

    def _compile(self, plan: Sequence[Operation], modes_in_plan: bool = False) -> None:
        """Use ``plan`` for every transfer; the manipulators on its buffers."""
        assert self.execution is not None
        self.execution.compile(plan, modes_in_plan=modes_in_plan,
                               mode_extra=self._mode_extra)
        p = self._jac_params
        if p is not None and {p.contact_role, p.vehicle_role} <= set(self.instances):
            self.jacobian = ContactJacobian(p, self.instances, self.system.connections,
                                            self.execution.value)
        self.manipulators = [self.jacobian] if self.jacobian and self.jacobian.active else []

    # ------------------------------------------------------------------ state
    @property
    def plan(self) -> TransferPlan:
        """The transfer plan in use (:mod:`~railcosim.orchestrator.cosim.transfer_plan`)."""
        assert self.execution is not None, "master: not set up"
        return self.execution.plan

    @property
    def modes(self) -> np.ndarray:
        """The contact modes as last transferred (a view)."""
        assert self.execution is not None, "master: not set up"
        return self.execution.modes

    def transfer(self) -> np.ndarray:
        """Move every connection's values at the current time; read the modes."""
        assert self.execution is not None, "master: not set up"
        return self.execution.transfer()

    def value(self, role: str, row: str) -> np.ndarray:
        """The master's buffer holding ``role.row`` as last transferred (a view)."""
        assert self.execution is not None, "master: not set up"
        return self.execution.value(role, row)

    def final_value(self, role: str, row: str) -> np.ndarray:
        """The buffer of ``role.row`` if it holds after each transfer what a get would
        read then (a view; KeyError otherwise): what an observer may record."""
        assert self.execution is not None, "master: not set up"
        return self.execution.final_value(role, row)

    # ------------------------------------------------------------------ stepping
    def step(self, h_ns: int) -> int:
        """Advance by at most ``h_ns`` (less when a switch is located); returns the time."""
        for manipulator in self.manipulators:
            manipulator.step_commencing(self._record.modes_changed)
        self._record.modes_changed = False
        self.algorithm.step(self.t_ns, h_ns)
        return self.t_ns

    def run(self, t_end_s: float) -> Statistics:
        """Step to ``t_end_s``; statistics (also kept on error, then re-raised)."""
        if not self._set_up:
            self.setup()
        t_end = to_ns(t_end_s)
        self.stats.t_start_s = to_s(self.t_ns)
        self.stats.t_reached_s = to_s(self.t_ns)
        for cb in self._record.calls["on_start"]:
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
            if self.jacobian is not None:
                self.stats.jacobian_updates = self.jacobian.updates
            for cb in self._record.calls["on_end"]:
                cb(self, error)
        return self.stats

    # ------------------------------------------------------------------ teardown
    def close(self) -> None:
        """Free saved states, terminate and free every instance (idempotent)."""
        if self.execution is not None:
            self.execution.free_all()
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
