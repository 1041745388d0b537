"""Two-point contact, the contact-mode logic and the resultants (model.md §2.5, C-27..C-36).

Numpy + ``common/jit.py`` (bundled into WheelRail.fmu). :func:`evaluate_contact` is
the one entry point the slave and the in-process reference solver call: everything
is vectorised over the wheelsets (arrays of shape ``(n,)``, per patch
``(patch, side, wheelset)``). The normal and creep forces of the wheels' patches
(a fixed-point iteration on the creep-force ratios, a few passes) are
``normal_problem``'s; this module chooses the patches (which wheels enter, keep or
leave two-point contact, the fallback) and sums the resultants. The formulas of
one patch or wheel are ``jitable`` functions, here and in ``normal_problem``,
``creep``, ``wear_indices`` and ``geometry_table``: this module calls them with
arrays, the compiled kernel (``contact_kernels``) with scalars, so each is written
once.

Modes per wheelset (``MODE_*``): 0 single-point at both wheels, 1 two-point
(tread + flange) at the left wheel, 2 two-point at the right wheel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.jit import jitable
from .creep import (
    absolute_yaw_rate,
    creepages,
    kalker_forces,
    saturation_scale,
)
from .geometry_table import RUN_FIELDS, RuntimeTable, outside_table
from .hertz import contact_area
from .normal_problem import (
    N_FLOOR,
    PATCH_SIDE_SIGN,
    SIDE_SIGN,
    ContactParams,
    solve_normal_problem,
)
from .wear_indices import contact_work, wheel_indices

MODE_SINGLE, MODE_TWO_LEFT, MODE_TWO_RIGHT = 0, 1, 2
#: derailment flag values
DERAIL_OK, DERAIL_NADAL, DERAIL_RANGE = 0, 1, 2
#: speed below which creepages use this value in the denominator [m/s]
V_MIN = 0.5
#: offset past an onset that selects the flange branch of the table [m]
_PAST = 2.0e-7
PATCHES = ("L1", "L2", "R1", "R2")


class ContactInputError(ValueError):
    """A kinematic input or load outside its allowed range (names variable and value)."""


@dataclass
class Kinematics:
    """Inputs of one evaluation, arrays of shape (n,) (SI, model.md §0 frames).

    V forward speed; y, vy wheelset lateral displacement/velocity; psi, dpsi yaw
    and yaw rate (from the local tangent); omega spin speed; Q_L, Q_R wheel loads
    (track-normal, > 0); y_rail_*, v_rail_* rail lateral displacement/velocity;
    k_rail_*, c_rail_* rail stiffness/damping; kappa curvature.
    """

    V: np.ndarray
    y: np.ndarray
    vy: np.ndarray
    psi: np.ndarray
    dpsi: np.ndarray
    omega: np.ndarray
    Q_L: np.ndarray
    Q_R: np.ndarray
    y_rail_L: np.ndarray
    y_rail_R: np.ndarray
    v_rail_L: np.ndarray
    v_rail_R: np.ndarray
    k_rail_L: np.ndarray
    k_rail_R: np.ndarray
    c_rail_L: np.ndarray
    c_rail_R: np.ndarray
    kappa: np.ndarray
    y_irr_L: np.ndarray | float = 0.0
    y_irr_R: np.ndarray | float = 0.0
    v_irr_L: np.ndarray | float = 0.0
    v_irr_R: np.ndarray | float = 0.0

    #: inputs that must be > 0 (wheel loads), >= 0 when running forward, >= 0 (rails)
    LOADS = ("Q_L", "Q_R")
    FORWARD = ("V", "omega")
    RAIL_SUPPORT = ("k_rail_L", "k_rail_R", "c_rail_L", "c_rail_R")

    def check(self) -> None:
        """Raise :class:`ContactInputError` for non-finite values or bad loads/speeds."""
        # fast path: one finite test over everything, one sign test per group
        vals = list(vars(self).values())
        try:
            allv = np.concatenate(vals)
        except ValueError:  # some scalars (e.g. y_irr = 0.0)
            allv = np.concatenate([np.atleast_1d(a) for a in vals])
        if (math.isfinite(float(np.sum(allv)))
                and float(np.min(np.concatenate([getattr(self, n) for n in self.LOADS]))) > 0
                and float(np.min(np.concatenate([getattr(self, n) for n in
                                                 self.FORWARD + self.RAIL_SUPPORT]))) >= 0):
            return
        for name, arr in vars(self).items():
            a = np.atleast_1d(np.asarray(arr, dtype=float))
            bad = np.nonzero(~np.isfinite(a))[0]
            if bad.size:
                k = int(bad[0])
                raise ContactInputError(f"{name}[{k + 1}] = {float(a[k])!r}; allowed: finite")
        for name in self.LOADS:
            a = np.asarray(getattr(self, name), dtype=float)
            bad = np.nonzero(a <= 0)[0]
            if bad.size:
                k = int(bad[0])
                raise ContactInputError(f"{name}[{k + 1}] = {float(a[k])!r} N; allowed > 0 "
                                        "(wheel unloaded: lost contact)")
        for name in self.FORWARD:
            a = np.asarray(getattr(self, name), dtype=float)
            bad = np.nonzero(a < 0)[0]
            if bad.size:
                k = int(bad[0])
                raise ContactInputError(f"{name}[{k + 1}] = {float(a[k])!r}; allowed >= 0 "
                                        "(forward running)")
        for name in self.RAIL_SUPPORT:
            a = np.asarray(getattr(self, name), dtype=float)
            bad = np.nonzero(a < 0)[0]
            if bad.size:
                k = int(bad[0])
                raise ContactInputError(f"{name}[{k + 1}] = {float(a[k])!r}; allowed >= 0")


@dataclass
class ContactResult:
    """Outputs of one evaluation (arrays of shape (n,) unless noted; SI).

    Fy_ws, Mz_ws, Tspin_ws : resultant lateral force [N], yaw moment [N.m] and
        spin torque [N.m] of the rails on each wheelset (track frame, C-30..C-32)
    F_rail_L, F_rail_R : lateral force of each wheel on its rail, +y [N]
    N : normal force per patch [N], dict over ``PATCHES`` (L1/R1 main or tread,
        L2/R2 flange in two-point contact, else 0)
    Fx, Ft, Mn, xi_x, xi_t, phi, work : per patch (dicts), creep forces on the
        wheel, creepages and contact work (C-34)
    Y_L, Y_R : lateral force of the rail on the wheel, positive toward the track
        centre (the flange-force sense) [N]; LV_L, LV_R = Y/Q
    nadal_L, nadal_R : Nadal's L/V limit at the steepest loaded patch
    delta_L, delta_R, r_L, r_R : contact angle and rolling radius of the main patch
    modes : contact mode per wheelset (int); derail : flag per wheelset (int)
    out_of_range : bool per wheelset (excursion outside the table)
    entry_margin : (2, n) distance of each wheel's excursion to its two-point onset,
        ``e_L - y_fc,L`` and ``y_fc,R - e_R`` [m] (>= 0: onset reached; -inf without
        an onset): the event function for entering two-point contact
    area : per patch (dict), Hertz contact area pi*a*b [m^2] (C-13a), 0 unloaded
    two_point_margin : (n,) smaller raw normal force [N] of the two-point solution
        where two-point contact was tried (< 0: rejected), +inf elsewhere: the event
        function for leaving it
    """

    Fy_ws: np.ndarray
    Mz_ws: np.ndarray
    Tspin_ws: np.ndarray
    F_rail_L: np.ndarray
    F_rail_R: np.ndarray
    N: dict
    Fx: dict
    Ft: dict
    Mn: dict
    xi_x: dict
    xi_t: dict
    phi: dict
    work: dict
    Y_L: np.ndarray
    Y_R: np.ndarray
    LV_L: np.ndarray
    LV_R: np.ndarray
    nadal_L: np.ndarray
    nadal_R: np.ndarray
    delta_L: np.ndarray
    delta_R: np.ndarray
    r_L: np.ndarray
    r_R: np.ndarray
    modes: np.ndarray
    derail: np.ndarray
    out_of_range: np.ndarray
    iterations: int
    entry_margin: np.ndarray | None = None
    two_point_margin: np.ndarray | None = None
    dFy_dvy: np.ndarray | None = None
    dFy_dy: np.ndarray | None = None
    dMz_ddpsi: np.ndarray | None = None
    dTspin_domega: np.ndarray | None = None
    area: dict | None = None

    @property
    def W_L(self) -> np.ndarray:
        """Contact work of the left wheel, both patches (C-34) [J/m]."""
        return self.work["L1"] + self.work["L2"]

    @property
    def W_R(self) -> np.ndarray:
        """Contact work of the right wheel, both patches (C-34) [J/m]."""
        return self.work["R1"] + self.work["R2"]


_SIDE = np.array(SIDE_SIGN)[:, None]       # (side, wheelset)


# ------------------------------------------------------- the formulas of one patch or wheel
@jitable
def creep_speed(V):
    """The forward speed in the creepages' denominators, bounded below by ``V_MIN`` (§2.4)."""
    return np.maximum(V, V_MIN)


@jitable
def constrained_rail_force(k_rail, c_rail, y, y_fc, y_irr, vy, v_irr):
    """Lateral force on the rail of a wheel in two-point contact (C-29).

    The rail is carried by the wheelset (``y_rail = y - y_fc``), so the force is its
    own spring-damper's on the elastic part (``y_irr``, ``v_irr``: the unstrained
    position of an irregular rail and its rate, model.md T-16).
    """
    return k_rail * (y - y_fc - y_irr) + c_rail * (vy - v_irr)


@jitable
def entry_margin(e, y_fc, side):
    """``e_L - y_fc,L`` (left), ``y_fc,R - e_R`` (right) [m]: >= 0 once the wheel's
    excursion reaches its two-point onset (C-33); -inf for ``y_fc = ±inf`` (none)."""
    return side * (e - y_fc)


@jitable
def fallback_excursions(e, y_fc, side):
    """Excursions of the single-point fallback of a rejected two-point wheel (C-33):
    on the tread (``e`` held on the tread side of the onset ``y_fc``) and on the flange
    (``e`` at least ``_PAST`` beyond it)."""
    return (side * np.minimum(side * e, side * y_fc),
            side * np.maximum(side * e, side * y_fc + _PAST))


@jitable
def patch_resultants(N, Fx, Ft, Mn, cos_d, sin_d, r, arm, side):
    """A patch's share of the resultants on the wheelset (C-30..C-32): lateral force
    ``Ft cos d - s N sin d``, yaw moment ``-s arm Fx + Mn cos d``, spin torque
    ``-r Fx - s Mn sin d``."""
    return (Ft * cos_d - side * N * sin_d, -side * arm * Fx + Mn * cos_d,
            -r * Fx - side * Mn * sin_d)


@jitable
def rate_terms(k11, k22, k23, xi_x, xi_t, phi, N, r, arm, V, mu):
    """A patch's share of the rate derivatives (C-36): ``r^2 f11 s / V``,
    ``arm^2 f11 s / V`` and ``f22 s / V``.

    ``f11 = k11 N^(2/3)``, ``f22 = k22 N^(2/3)`` and ``s``, the cubic law's secant
    scale ``S(beta)/beta``, at the patch's normal force ``N`` (0 unloaded;
    :func:`rate_derivatives`).
    """
    n = np.maximum(N, N_FLOOR)
    n23 = n ** (2.0 / 3.0)
    f11, f22 = k11 * n23, k22 * n23
    fx, ft = kalker_forces(f11, f22, k23 * n, xi_x, xi_t, phi)
    s = saturation_scale(np.hypot(fx, ft) / (mu * n)) * (N > 0)
    return r ** 2 * f11 * s / V, arm ** 2 * f11 * s / V, f22 * s / V


# ---------------------------------------------------------------- the numpy evaluation
def rate_derivatives(geo: dict, N: np.ndarray, cr: tuple, two: np.ndarray, V: np.ndarray,
                     k_r: np.ndarray, c_r: np.ndarray, mu: float) -> dict[str, np.ndarray]:
    """Secant derivatives of the wheelset resultants w.r.t. its own rates (model.md C-36).

    With the saturation scale ``s = S(beta)/beta`` held (secant creep stiffness, never
    below the tangent one for the concave cubic law), per patch ``f11 = k11 N^(2/3)``,
    ``f22 = k22 N^(2/3)`` (:func:`rate_terms`):

    * ``dTspin/dOmega = -sum r^2 f11 s / V``   (from xi_x, C-17)
    * ``dMz/d(dpsi) = -sum arm^2 f11 s / V``   (from xi_x)
    * ``dFy/dvy = -sum f22 s / V`` over single-point wheels, ``-c_r`` at a two-point
      wheel (its lateral force is the constrained-rail force, C-29), and
      ``dFy/dy = -k_r`` there (0 at single-point wheels: gravitational stiffness is
      small beside it and is left to the held force).

    The spin-creepage coupling (f23, f33) is left out: the estimates only need to
    bound the creep damping from below by half (model.md V-19b) to stabilise the
    held-force coupling; the held forces stay exact at the communication points.
    """
    spin, yaw, lat = rate_terms(geo["k11"], geo["k22"], geo["k23"], cr[0], cr[1], cr[2], N,
                                geo["r"], geo["arm"], V[None, None, :], mu)
    lat_wheel = -lat.sum(axis=0)                                        # (side, n)
    return {"dFy_dvy": np.where(two, -c_r, lat_wheel).sum(axis=0),
            "dFy_dy": np.where(two, -k_r, 0.0).sum(axis=0),
            "dMz_ddpsi": -yaw.sum(axis=(0, 1)), "dTspin_domega": -spin.sum(axis=(0, 1))}


def evaluate_contact(table: RuntimeTable, params: ContactParams, kin: Kinematics,
                     modes_prev: np.ndarray, check: bool = True) -> ContactResult:
    """Contact forces of all wheelsets at one instant (model.md §2.5, C-26..C-35).

    The study's consistency procedure per wheelset: start from ``modes_prev``
    (hysteresis: a wheel in two-point stays so while both its normal forces are
    positive); from single-point, enter two-point at a wheel whose excursion
    ``e = y - y_rail`` reaches the flange clearance (the two-point onset of the
    table); accept two-point only with positive normal forces at both points,
    otherwise fall back to single-point (tread if the flange force was negative,
    flange if the tread force was negative).
    """
    if check:
        kin.check()
    modes_prev = np.asarray(modes_prev, dtype=np.int64)
    V = creep_speed(np.asarray(kin.V, dtype=float))
    yaw_abs = absolute_yaw_rate(kin.dpsi, kin.V, kin.kappa)
    e = np.array([kin.y - kin.y_rail_L, kin.y - kin.y_rail_R])          # (side, n)
    edot = np.array([kin.vy - kin.v_rail_L, kin.vy - kin.v_rail_R])
    Q = np.array([kin.Q_L, kin.Q_R], dtype=float)
    out_of_range = np.any(outside_table(table.y, e), axis=0)
    margin = entry_margin(e, table.yfc[:, None], _SIDE)
    cand = np.where(modes_prev == MODE_TWO_LEFT, MODE_TWO_LEFT,
                    np.where(modes_prev == MODE_TWO_RIGHT, MODE_TWO_RIGHT,
                             np.where(margin[0] >= 0, MODE_TWO_LEFT,
                                      np.where(margin[1] >= 0, MODE_TWO_RIGHT, MODE_SINGLE))))
    for side, mode in ((0, MODE_TWO_LEFT), (1, MODE_TWO_RIGHT)):
        if not table.has_onset[side]:
            cand = np.where(cand == mode, MODE_SINGLE, cand)
    two = np.array([cand == MODE_TWO_LEFT, cand == MODE_TWO_RIGHT])     # (side, n)
    k_r = np.array([kin.k_rail_L, kin.k_rail_R], dtype=float)
    c_r = np.array([kin.c_rail_L, kin.c_rail_R], dtype=float)
    zero = np.zeros_like(kin.y)
    y_irr = np.array([zero + kin.y_irr_L, zero + kin.y_irr_R])
    v_irr = np.array([zero + kin.v_irr_L, zero + kin.v_irr_R])
    F_two = constrained_rail_force(k_r, c_r, kin.y, table.yfc0[:, None], y_irr, kin.vy, v_irr)

    single = table.evaluate_both(e)                                     # (field, side, n)
    tread = np.where(two[None], table.on_tread[:, :, None], single)
    garr = np.empty((single.shape[0], 2) + single.shape[1:])          # (field, patch, side, n)
    garr[:, 0] = tread
    garr[:, 1] = table.on_flange[:, :, None]
    geo = {f: garr[k] for k, f in enumerate(RUN_FIELDS)}

    def creep_of(g: dict) -> tuple:
        return creepages(V, kin.omega, g["r"], g["arm"], PATCH_SIDE_SIGN, g["delta"], edot[None],
                         kin.psi, yaw_abs)

    cr = creep_of(geo)
    forces, n_raw, iters = solve_normal_problem(Q, F_two, geo, two, cr, params)
    failed = two & ~((n_raw[0] > 0) & (n_raw[1] > 0))
    tried = two[0] | two[1]
    nmin = np.min(np.where(two[None], n_raw, np.inf), axis=(0, 1))
    two_point_margin = np.where(tried, nmin, np.inf)
    if np.any(failed):
        # fall back to single-point: tread if the flange pulled, flange if the tread did
        e_tread, e_flange = fallback_excursions(e, table.yfc0[:, None], _SIDE)
        fb = table.evaluate_both(np.where(n_raw[1] <= 0, e_tread, e_flange))
        geo_fb = {f: np.stack([fb[k], fb[k]]) for k, f in enumerate(RUN_FIELDS)}
        cr_fb = creep_of(geo_fb)
        no_two = np.zeros_like(two)
        f_fb, _, it2 = solve_normal_problem(Q, F_two, geo_fb, no_two, cr_fb, params)
        iters = max(iters, it2)
        m = failed[None]
        forces = {k: np.where(m, f_fb[k], v) for k, v in forces.items()}
        geo = {k: np.where(m & (np.arange(2)[:, None, None] == 0), geo_fb[k], v)
               for k, v in geo.items()}
        cr = tuple(np.where(m, a, b) for a, b in zip(cr_fb, cr, strict=True))
        cand = np.where(failed[0] | failed[1], MODE_SINGLE, cand)

    d = geo["delta"]
    N, Fx, Ft, Mn = forces["N"], forces["Fx"], forces["Ft"], forces["Mn"]
    fy, mz, ts = patch_resultants(N, Fx, Ft, Mn, np.cos(d), np.sin(d), geo["r"], geo["arm"],
                                  PATCH_SIDE_SIGN)
    fy_wheel = fy.sum(axis=0)                                           # (side, n)
    active = N > 0
    xi = [np.where(active, c, 0.0) for c in cr]
    work = contact_work(Fx, Ft, xi[0], xi[1])
    area = contact_area(geo["ca"], geo["cb"], N)
    dmax = np.where(active, d, 0.0).max(axis=0)                         # (side, n)
    Y, LV, nad, climbing = wheel_indices(fy_wheel, _SIDE, Q, dmax, params.mu)
    derail = np.where(out_of_range, DERAIL_RANGE,
                      np.where(np.any(climbing, axis=0), DERAIL_NADAL, DERAIL_OK))

    def per_patch(a: np.ndarray) -> dict:
        return {"L1": a[0, 0], "L2": a[1, 0], "R1": a[0, 1], "R2": a[1, 1]}

    two_final = np.array([cand == MODE_TWO_LEFT, cand == MODE_TWO_RIGHT])
    deriv = rate_derivatives(geo, N, cr, two_final, V, k_r, c_r, params.mu)

    return ContactResult(
        Fy_ws=fy_wheel.sum(axis=0), Mz_ws=mz.sum(axis=(0, 1)), Tspin_ws=ts.sum(axis=(0, 1)),
        F_rail_L=-fy_wheel[0], F_rail_R=-fy_wheel[1],
        N=per_patch(N), Fx=per_patch(Fx), Ft=per_patch(Ft), Mn=per_patch(Mn),
        xi_x=per_patch(xi[0]), xi_t=per_patch(xi[1]), phi=per_patch(xi[2]),
        work=per_patch(work), area=per_patch(area), Y_L=Y[0], Y_R=Y[1], LV_L=LV[0], LV_R=LV[1],
        nadal_L=nad[0], nadal_R=nad[1], delta_L=d[0, 0], delta_R=d[0, 1],
        r_L=geo["r"][0, 0], r_R=geo["r"][0, 1],
        modes=cand.astype(np.int64), derail=derail.astype(np.int64),
        out_of_range=out_of_range, iterations=iters, entry_margin=margin,
        two_point_margin=two_point_margin, **deriv,
    )
