"""Manipulators: what acts on the FMUs between the algorithm's steps.

A manipulator (libcosim's term) is told before every communication step, with
:meth:`Manipulator.step_commencing`, whether the contact modes changed since the
last one, and may set FMU inputs then. The one railcosim has estimates the
contact derivatives the Vehicle needs (docs/model.md V-19) when the contact FMU
does not provide them (:class:`ContactJacobian`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .connections import Connection
from .fmu_instance import FmuInstance


class Manipulator(Protocol):
    """Acts on the FMUs before each communication step."""

    def step_commencing(self, modes_changed: bool) -> None: ...


@dataclass(frozen=True)
class JacobianParams:
    """Contact derivatives passed to the Vehicle (docs/model.md V-19).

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


class ContactJacobian:
    """Finite-difference contact derivatives -> Vehicle inputs (see :class:`JacobianParams`).

    instances : the set-up FMU instances by role
    connections : the system's connections (a derivative connected into the Vehicle
        is the contact FMU's own and is not estimated)
    value : ``(role, row)`` -> the transfer buffer of that row (the values the
        transfer set on the contact inputs, and the contact outputs it read)
    """

    def __init__(self, params: JacobianParams, instances: Mapping[str, FmuInstance],
                 connections: Sequence[Connection],
                 value: Callable[[str, str], np.ndarray]) -> None:
        self.params = params
        wr = instances[params.contact_role]
        ve = instances[params.vehicle_role]
        connected = {c.input for c in connections if c.target == params.vehicle_role}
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
        sources = {c.input: c for c in connections if c.target == params.contact_role}
        self.base_in = [value(sources[i].source, sources[i].output) for _o, i, _t, _d in rows]
        self.base_out = [value(params.contact_role, o) for o, _i, _t, _d in rows]

    def step_commencing(self, modes_changed: bool) -> None:
        """Update the derivatives when due (see :meth:`due`)."""
        if self.due(modes_changed):
            self.update()

    def due(self, modes_changed: bool) -> bool:
        """Every ``every``-th step and after a mode change (counts the steps)."""
        if not self.active:
            return False
        due = modes_changed or self.count % self.params.every == 0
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
