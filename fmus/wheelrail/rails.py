"""Laterally flexible rails: one massless spring-damper per wheel (model.md §1.2).

The elastic lateral displacement ``y_e`` of each rail under each wheel obeys
``c ẏ_e + k y_e = F`` (T-7), ``F`` the lateral force of the wheel on the rail
(+y). The rail's total position adds the unstrained (irregularity) part,
``y_rail = y_e + y_irr`` (T-14). WheelRail.fmu holds the eight ``y_e`` as its
continuous state: ``F`` depends on the rail velocity through the lateral
creepage (C-18), so the rail velocity solves ``c v + k y_e = F(v)`` (T-17) where
``F`` is computed, and no algebraic loop crosses an FMU boundary (model.md §4.1).

Over a communication step the force is held and T-7 is integrated exactly (T-8);
no step-size limit arises from the rail time constant ``c/k``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

from ..common.jit import jitable

R = TypeVar("R")


def rail_decay(k: np.ndarray, c: np.ndarray, h: float,
               out: np.ndarray | None = None) -> np.ndarray:
    """The rail's decay factor over ``h`` [s], ``exp(-k h / c)`` (T-8), into ``out``.

    numpy in both paths, never compiled: numpy's vectorised ``exp`` (its AVX-512
    loop) and libm's, which compiled code calls, differ by 1 ulp at some arguments
    (about 5 % of them on this machine's CPUs), so a compiled ``exp`` here would
    not reproduce the numpy path bit for bit. ``-k h`` is formed as ``k (-h)``
    (the same value: a sign change is exact), so ``out`` needs no temporary.
    """
    arg = np.multiply(k, -h, out=out)
    arg = np.divide(arg, c, out=out)
    return np.exp(arg, out=out)


@jitable
def rail_relax(y, force, k, decay):
    """Elastic rail displacement ``F/k + (y - F/k) decay`` after a step whose decay
    factor is ``decay`` (:func:`rail_decay`) with the force held (T-8); arrays or
    scalars (``jitable``: the compiled glue, ``rail_kernels.py``, calls it per rail)."""
    y_static = force / k
    return y_static + (y - y_static) * decay


def rail_step(y: np.ndarray, force: np.ndarray, k: np.ndarray, c: np.ndarray,
              h: float) -> np.ndarray:
    """Elastic rail displacement after ``h`` [s] with the force held (T-8).

    ``y(t+h) = F/k + (y(t) - F/k) exp(-k h / c)``; arrays broadcast per wheel.
    """
    return rail_relax(y, force, k, rail_decay(k, c, h))


@jitable
def rail_velocity(y: np.ndarray, force: np.ndarray, k: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Elastic rail lateral velocity [m/s] at the current force (T-7): ``(F - k y)/c``."""
    return (force - k * y) / c


@jitable
def rail_residual(v, y, k, c, F):
    """``g(v) = c v + k y - F(v)`` [N] of T-17 at the rail velocity ``v`` and force ``F``."""
    return c * v + k * y - F


@jitable
def newton_correction(g, c, slope):
    """The Newton-secant correction of the rail velocity, ``-g / (c - dF/dv)`` [m/s] (T-17)."""
    return -g / (c - slope)


@jitable
def secant_slope(F_new, F, dv):
    """The secant slope ``dF/dv`` of a rail's force over a correction ``dv``, taken as 0
    where positive (a change of contact state between the two iterates) [N.s/m]."""
    return np.minimum((F_new - F) / dv, 0.0)


@dataclass(frozen=True)
class RailSolution:
    """The rail velocities of :func:`solve_rail_velocity` and how they were found.

    v : elastic rail velocity of each rail [m/s]
    slope : secant slope ``dF/dv`` of each rail's force [N.s/m] (<= 0), the next
        solve's first Newton slope
    iterations : Newton-secant corrections made (0: the first guess passed the test)
    residual : largest ``|c v + k y - F(v)| / c`` at the returned ``v`` [m/s]
    """

    v: np.ndarray
    slope: np.ndarray
    iterations: int
    residual: float

    @property
    def converged(self) -> bool:
        return bool(np.isfinite(self.residual))


def solve_rail_velocity(force: Callable[[np.ndarray], np.ndarray], y: np.ndarray,
                        k: np.ndarray, c: np.ndarray, v0: np.ndarray, slope0: np.ndarray,
                        *, atol: float = 1.0e-9, max_iterations: int = 30) -> RailSolution:
    """Solve ``g(v) = c v + k y - F(v) = 0`` for every rail (T-17).

    ``force(v)`` evaluates the contact with the elastic rail velocities ``v`` and
    returns the lateral force of each wheel on its rail [N]; its last call is at
    the returned ``v``, so a caller that keeps the rest of that evaluation has the
    contact at the solution. Each rail's force depends on its own velocity only
    (each wheel's normal forces follow from its own load, C-26 … C-29), so the
    Jacobian is diagonal: one Newton-secant iteration per rail, started from
    ``v0`` with the slopes ``slope0`` (``dF/dv``; 0 gives a fixed-point first step).

    ``dF/dv <= 0`` (a rail moving with the wheel lowers the creepage), so
    ``g'(v) = c - dF/dv >= c > 0``: the root is unique, and ``|g|/c <= atol`` bounds
    the velocity error by ``atol`` [m/s] (1e-7 m/s: a creep-force error below 0.1 N
    on the stiff rail). A wheel in two-point contact has ``F`` independent
    of ``v`` (C-29): one correction is exact. Slopes measured positive (a change
    of contact state between two iterates) are taken as 0.

    Returns a :class:`RailSolution`; ``residual`` is ``inf`` when
    ``max_iterations`` corrections did not reach ``atol``.

    The procedure is written twice (here over arrays with masks, in
    ``rail_kernels.solve_rails`` as loops), around the same formulas
    (:func:`rail_residual`, :func:`newton_correction`, :func:`secant_slope`);
    ``tests/unit/test_wheelrail_rail_kernels.py`` ties the two.
    """
    v = np.array(v0, dtype=float)
    slope = np.minimum(slope0, 0.0)
    F = force(v)
    g = rail_residual(v, y, k, c, F)
    err = np.abs(g) / c
    worst = float(err.max())
    iterations = 0
    while worst > atol:
        if iterations == max_iterations:
            return RailSolution(v, slope, iterations, float("inf"))
        dv = newton_correction(g, c, slope)
        dv[err <= atol] = 0.0  # the converged rails stay where they are
        F_new = force(v + dv)
        moved = dv != 0.0
        slope[moved] = secant_slope(F_new[moved], F[moved], dv[moved])
        v, F = v + dv, F_new
        g = rail_residual(v, y, k, c, F)
        err = np.abs(g) / c
        worst = float(err.max())
        iterations += 1
    return RailSolution(v, slope, iterations, worst)


def solve_rails(contact: Callable[[np.ndarray], tuple[R, np.ndarray]], y: np.ndarray,
                k: np.ndarray, c: np.ndarray, v0: np.ndarray, slope0: np.ndarray, *,
                atol: float, max_iterations: int) -> tuple[R, np.ndarray, RailSolution]:
    """The massless rails with the contact (T-17), warm-started from ``v0``, ``slope0``.

    ``contact(v)`` evaluates the contact at the elastic rail velocities ``v`` and
    returns ``(result, force of each wheel on its rail [N])``. Returns the result and
    the force of the evaluation at the solution (the last one made) and the
    :class:`RailSolution` of :func:`solve_rail_velocity`, whose ``v`` and ``slope``
    are the caller's next warm start or the base of its own. WheelRail.fmu
    (``slave.py``) and the reference solver (``railcosim.analysis``) both step their
    rails through this function.
    """
    last: list[tuple[R, np.ndarray]] = []

    def force(v: np.ndarray) -> np.ndarray:
        last[:] = [contact(v)]
        return last[0][1]

    sol = solve_rail_velocity(force, y, k, c, v0, slope0, atol=atol,
                              max_iterations=max_iterations)
    result, f_rail = last[0]
    return result, f_rail, sol
