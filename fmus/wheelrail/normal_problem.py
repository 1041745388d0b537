"""The normal problem of a wheel: normal and creep forces of its patches (model.md C-26..C-29).

Numpy + ``common/jit.py`` (bundled into WheelRail.fmu). A single-point wheel has
one patch, ``N (cos d + s tau sin d) = Q`` (C-26); a two-point wheel two, with the
vertical balance and the lateral one against the constrained-rail force
(C-27..C-29), solved by Cramer's rule. ``tau = Ft/N`` comes from the creep law at
the current normal force: :func:`solve_normal_problem` iterates to the fixed point,
over all wheels and patches at once. The formulas of one wheel are ``jitable``:
this module calls them with arrays, the compiled kernel (``contact_kernels``)
with scalars. Which wheels are in two-point contact, and the fallback when a
normal force comes out negative, is the procedure's (``contact_procedure``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.jit import jitable
from .creep import kalker_cubic, kalker_slopes, kalker_spin_ratio
from .fastsim import patch_forces

#: sign of each side (left, right) in the formulas: sigma of model.md §2.4
SIDE_SIGN = (1.0, -1.0)
#: the floor of a patch's normal force in the creep law (an unloaded patch) [N]
N_FLOOR = 1e-9


@dataclass(frozen=True)
class ContactParams:
    """Run-time contact parameters: friction coefficient, creep law, iteration control.

    ``creep_law``: one of :data:`CREEP_LAWS`, ``"kalker_cubic"`` (Kalker's linear law
    with the cubic saturation, C-20..C-22) or ``"fastsim"`` (Kalker's simplified
    theory, C-21a..C-21c).
    """

    mu: float = 0.3
    max_iter: int = 30
    tol: float = 1e-9
    creep_law: str = "kalker_cubic"

    def __post_init__(self) -> None:
        if self.creep_law not in CREEP_LAWS:
            raise ValueError(f"creep_law = {self.creep_law!r}; allowed: "
                             + ", ".join(CREEP_LAWS))

    @property
    def law_index(self) -> int:
        """The creep law as the compiled kernel's integer (index into CREEP_LAWS)."""
        return CREEP_LAWS.index(self.creep_law)


#: the creep laws, in the compiled kernel's numbering
CREEP_LAWS = ("kalker_cubic", "fastsim")

PATCH_SIDE_SIGN = np.array(SIDE_SIGN)[None, :, None]  # (patch, side, wheelset)


@jitable
def normal_start(Q, cos_tread, cos_flange):
    """First guess of the fixed point (C-26..C-28): ``Q / cos d`` on the tread (or
    single) patch, half of that on the flange patch of a two-point wheel."""
    return Q / cos_tread, 0.5 * Q / cos_flange


@jitable
def patch_balance(cos_d, side_sin_d, tau):
    """Vertical and lateral force of a patch per unit normal force, with its lateral
    creep force ``Ft = tau N``: ``cos d + s tau sin d``, ``s sin d - tau cos d`` (C-26..C-28)."""
    return cos_d + tau * side_sin_d, side_sin_d - tau * cos_d


@jitable
def single_point_normal(Q, a1):
    """Normal force of a single-point wheel (C-26): ``N a1 = Q``."""
    return Q / a1


@jitable
def two_point_determinant(a1_t, a2_t, a1_f, a2_f):
    """Determinant of the two-point equations (C-27, C-28) in ``(N_tread, N_flange)``."""
    return a1_t * a2_f - a1_f * a2_t


@jitable
def two_point_normal(Q, F_rail, a1_t, a2_t, a1_f, a2_f, det):
    """Tread and flange normal forces of a two-point wheel (C-27, C-28; Cramer's rule)."""
    return (Q * a2_f - a1_f * F_rail) / det, (a1_t * F_rail - a2_t * Q) / det


def solve_normal_problem(Q, F_two, geo: dict, two: np.ndarray, cr: tuple, params: ContactParams):
    """Normal and creep forces of all wheels and patches at once (C-26..C-29).

    Arrays are shaped ``(patch, side, wheelset)`` = ``(2, 2, n)``; ``Q``, ``F_two``
    and ``two`` are ``(side, wheelset)``. Single-point (patch 1 only):
    ``N1 (cos d1 + s tau1 sin d1) = Q``. Two-point: vertical
    ``sum_k N_k (cos d_k + s tau_k sin d_k) = Q`` and lateral
    ``sum_k N_k (s sin d_k - tau_k cos d_k) = F_rail`` (the constrained-rail force),
    with ``s`` = +1 left, -1 right, ``tau_k = Ft_k/N_k`` from the creep law at the
    current ``N_k``: a fixed-point iteration on ``tau`` (a few passes).
    Returns per-patch ``N, Fx, Ft, Mn`` (final forces = ratios x N, so the wheel is
    exactly in equilibrium), the raw ``N`` (sign tells why two-point failed), and
    the iteration count.
    """
    d = geo["delta"]
    cd, sd = np.cos(d), np.sin(d)
    sgn_sd = PATCH_SIDE_SIGN * sd
    N = np.empty_like(d)
    N[0], n_flange = normal_start(Q, cd[0], cd[1])
    N[1] = np.where(two, n_flange, 0.0)
    mu = params.mu
    slopes = kalker_slopes(geo["k11"], geo["k22"], geo["k23"], *cr)
    qmax = 1.0 + float(Q.max())
    it = 0
    fastsim = params.creep_law == "fastsim"
    for it in range(1, params.max_iter + 1):  # noqa: B007
        Np = np.maximum(N, N_FLOOR)
        if fastsim:  # (C-21a..c), patch by patch
            rx, rt, rm = _fastsim_ratios(geo, Np, cr, mu, two)
        else:
            rx, rt, scale, n23 = kalker_cubic(*slopes, Np, mu)
        a1, a2 = patch_balance(cd, sgn_sd, rt)
        det = np.where(two, two_point_determinant(a1[0], a2[0], a1[1], a2[1]), 1.0)
        n_tread, n_flange = two_point_normal(Q, F_two, a1[0], a2[0], a1[1], a2[1], det)
        new = np.empty_like(N)
        new[0] = np.where(two, n_tread, single_point_normal(Q, a1[0]))
        new[1] = np.where(two, n_flange, 0.0)
        change = float(np.abs(new - N).max())
        N = new
        if change <= params.tol * qmax:
            break
    if not fastsim:
        rm = kalker_spin_ratio(geo["k23"], geo["k33"], cr[1], cr[2], Np, n23, scale)
    Np = np.maximum(N, 0.0)
    return dict(N=Np, Fx=rx * Np, Ft=rt * Np, Mn=rm * Np), N, it


def _fastsim_ratios(geo: dict, Np: np.ndarray, cr: tuple, mu: float,
                    two: np.ndarray) -> tuple:
    """``Fx/N, Ft/N, Mn/N`` of every patch by FASTSIM (C-21a..C-21c); 0 for the unloaded
    second patch of a single-point wheel."""
    out = np.zeros((3,) + Np.shape)
    for idx in np.ndindex(Np.shape):
        if idx[0] == 1 and not two[idx[1:]]:
            continue
        f = patch_forces(float(geo["ca"][idx]), float(geo["cb"][idx]), float(geo["k11"][idx]),
                         float(geo["k22"][idx]), float(geo["k23"][idx]), float(Np[idx]),
                         float(cr[0][idx]), float(cr[1][idx]), float(cr[2][idx]), mu)
        out[(slice(None),) + idx] = f
    return out[0] / Np, out[1] / Np, out[2] / Np
