"""The Vehicle's per-step formulas, the one form both paths run (docs/model.md §3.3-§3.8).

Each formula of a step is written once: here, in the element laws
(:mod:`suspension`) or in the steering law (:mod:`steering`). They
are plain Python and numpy that numba compiles (``common/jit.py`` ``jitable``): the
numpy implementation (:mod:`eom`, :mod:`affine`,
:mod:`integrator`) calls them as plain Python, the compiled kernels
(:mod:`kernels`) compile them inline. Array positions come from
:mod:`layout`.

They loop over the 4 wheelsets, 2 trucks and 7 stations where numpy would
broadcast over a handful of values: compiled, a loop allocates nothing (the track
terms in numpy's array form cost 3.0 us compiled against 0.7 us as loops), and in
Python the loops cost less than numpy's per-call overhead on arrays this small
(35-70 us against 65-155 us for the track terms).

Compiled, numpy's array forms cost compile time (about 0.2 s CPU per array
expression, 3 s for the first copy of an array into a slice, 7 s for numba's BLAS
``np.dot``), so the code the kernels reach loops where a loop costs Python little,
fills slices in place, and :func:`matvec` is numpy's ``M @ v`` in Python and a loop
in the kernels.

numba keys the kernels' on-disk cache on ``kernels.py`` alone: after
editing this module (or the laws it calls) in a source tree, delete
``fmus/vehicle/__pycache__/kernels*.nb*`` (a built FMU compiles anew).
"""

from __future__ import annotations

import math

import numpy as np

from ..common import jit
from ..common.jit import jitable
from .layout import (
    N_POS,
    N_ROWS,
    N_STATES,
    N_STATIONS,
    N_TR,
    N_WS,
    O_GAMMA,
    O_QL,
    O_QR,
    O_WREL,
    OUT,
    P_A,
    P_B,
    P_FORCED,
    P_G,
    P_HCS,
    P_IWY,
    P_IWZ,
    P_LS,
    P_MC,
    P_MT,
    P_MW,
    P_RO,
    P_ZC,
    P_ZS,
    P_ZT,
    Q_FC,
    Q_PC,
    Q_PT,
    Q_PW,
    Q_YC,
    Q_YT,
    Q_YW,
    ROW_B2,
    ROW_FZ,
    ROW_PY,
    ROW_PZ,
    ROW_S2,
    ROW_SX,
    ROW_SY,
    ST_C,
    ST_T,
    ST_WS,
    WS_PER_TRUCK,
    X_OMEGA,
)
from .parameter_set import G0
from .steering import interaxle_deflections, steering_offset, truck_sign
from .suspension import friction_damper_moment

# first index of each block, as the integer constants the kernels compile
_PY, _PZ, _SY, _SX = ROW_PY.start, ROW_PZ.start, ROW_SY.start, ROW_SX.start
_FZ, _B2, _S2 = ROW_FZ.start, ROW_B2.start, ROW_S2.start
_YW, _PW, _YT, _PT = Q_YW.start, Q_PW.start, Q_YT.start, Q_PT.start
_WS, _T = ST_WS.start, ST_T.start
_OMEGA = X_OMEGA.start

#: Safety factor on the RK4 stability limits of the contact-derivative modes (V-22).
CONTACT_STEP_FACTOR = 2.0


def matvec(M: np.ndarray, v: np.ndarray, r0: int, r1: int) -> np.ndarray:
    """Rows ``r0:r1`` of ``M @ v``: numpy's product in Python (of the whole matrix, so
    with the rounding of ``M @ v``), a loop over those rows compiled (numba's ``np.dot``
    would add seconds of compile time to the kernels)."""
    return (M @ v)[r0:r1]


def matvec2(M: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``M @ a`` and ``M @ b`` (:func:`matvec`; compiled, one loop over ``M``)."""
    return M @ a, M @ b


if jit.AVAILABLE:  # numba's implementations of matvec and matvec2
    from numba.extending import overload

    @overload(matvec, jit_options={"nogil": True})
    def _matvec_compiled(M, v, r0, r1):
        def rows(M, v, r0, r1):
            out = np.empty(r1 - r0)
            for r in range(r0, r1):
                s = 0.0
                for c in range(M.shape[1]):
                    s += M[r, c] * v[c]
                out[r - r0] = s
            return out
        return rows

    @overload(matvec2, jit_options={"nogil": True})
    def _matvec2_compiled(M, a, b):
        def both(M, a, b):
            out_a, out_b = np.empty(M.shape[0]), np.empty(M.shape[0])
            for r in range(M.shape[0]):
                sa = sb = 0.0
                for c in range(M.shape[1]):  # two independent sums: half the latency
                    sa += M[r, c] * a[c]
                    sb += M[r, c] * b[c]
                out_a[r], out_b[r] = sa, sb
            return out_a, out_b
        return both


# ------------------------------------------------------------------ track (§3.3, §3.6)
@jitable
def station_offsets(x, k, k_ref, dk, dk_ref, V):
    """Heading and lateral position of the centreline at a station ``x`` from its
    parent station, and their rates (V-2 wheelset in truck, V-3 truck under carbody).

    ``k``, ``dk``: curvature [1/m] and its along-track rate [1/m^2] at the station;
    ``k_ref``, ``dk_ref``: at the parent. Returns ``(dtheta, ddtheta/dt, Y, dY/dt)``:
    ``x (k + k_ref)/2``, ``x^2 (2 k_ref + k)/6`` and their rates at speed ``V``.
    """
    return (x * (k + k_ref) / 2.0, V * x * (dk + dk_ref) / 2.0,
            x * x * (2.0 * k_ref + k) / 6.0, V * x * x * (2.0 * dk_ref + dk) / 6.0)


@jitable
def track_accelerations(V, k, phi):
    """Lateral and track-normal acceleration of a body at rest in its track frame
    (V-13, model.md §0 eq. 0-1): ``V^2 k cos(phi) - g sin(phi)``, ``g cos(phi) +
    V^2 k sin(phi)`` [m/s^2]."""
    c, s = math.cos(phi), math.sin(phi)
    return V * V * k * c - G0 * s, G0 * c + V * V * k * s


@jitable
def track_roll_acceleration(V, dphi_front, dphi_rear, half_spacing):
    """Roll acceleration of the track plane over a body (V-13): ``V^2 d2phi_se/ds^2``
    by central differences of the rates ``dphi_se/ds`` at two stations +/- half_spacing."""
    return V * V * (dphi_front - dphi_rear) / (2.0 * half_spacing)


@jitable
def track_terms(kappa, dkappa, phi, dphi, V, xw, xT, pv):
    """The terms of the track geometry inputs at the 7 stations (V-2, V-3, V-8, V-10,
    V-13, V-17).

    Returns ``(d0, dd0, frame_acc, a_y, a_z, ddphi_T, pend)``: the curving offsets of
    the 18 element deflections (with the steering offset of the centred vehicle) and
    their rates, the frame accelerations of the 15 positions, the lateral and
    track-normal accelerations at the stations, the track roll acceleration at each
    truck and the carbody's pendulum stiffness ``m_c a_z h_cs``. ``xw``, ``xT``: the
    wheelsets' and trucks' x in their parent frames; ``pv``: the parameter vector.
    """
    b = pv[P_B]
    d0 = np.zeros(N_ROWS)
    dd0 = np.zeros(N_ROWS)
    dth_w = np.empty(N_WS)
    Yp = np.empty(N_WS)
    for i in range(N_WS):  # (V-2) wheelset station relative to its truck station
        s, t = _WS + i, _T + i // WS_PER_TRUCK
        dth_w[i], ddth, Yp[i], dY = station_offsets(xw[i], kappa[s], kappa[t], dkappa[s],
                                                    dkappa[t], V)
        d0[_PY + i], dd0[_PY + i] = Yp[i], dY
        d0[_PZ + i], dd0[_PZ + i] = dth_w[i], ddth
    ddphi_T = np.empty(N_TR)
    for j in range(N_TR):
        t = _T + j
        lead, trail = WS_PER_TRUCK * j, WS_PER_TRUCK * j + 1
        # (V-3) truck station relative to the carbody station
        dth_T, ddth_T, Yc, dYc = station_offsets(xT[j], kappa[t], kappa[ST_C], dkappa[t],
                                                 dkappa[ST_C], V)
        d0[_SY + j], dd0[_SY + j] = -Yc, -dYc
        d0[_SX + j] = phi[t] - phi[ST_C]  # (V-8) track twist, truck to carbody station
        dd0[_SX + j] = -V * (dphi[ST_C] - dphi[t])
        d0[_FZ + j], dd0[_FZ + j] = dth_T, ddth_T
        gamma0 = 0.0
        if pv[P_FORCED] != 0.0:  # (V-10) steering offset of the centred vehicle
            gamma0 = steering_offset(Yp[lead], Yp[trail], 0.0, dth_T, 0.0, truck_sign(j), b,
                                     pv[P_G])
        # (V-9) the interaxle deflections of the curving offsets
        bend, shear = interaxle_deflections(Yp[lead], Yp[trail], dth_w[lead], dth_w[trail], b)
        d0[_B2 + j] = bend - gamma0
        d0[_S2 + j] = shear
        ddphi_T[j] = track_roll_acceleration(V, dphi[_WS + lead], dphi[_WS + trail], b)
    a_y = np.empty(N_STATIONS)
    a_z = np.empty(N_STATIONS)
    for s in range(N_STATIONS):  # (V-13)
        a_y[s], a_z[s] = track_accelerations(V, kappa[s], phi[s])
    ddphi_c = track_roll_acceleration(V, dphi[_T], dphi[_T + 1], pv[P_LS])
    frame_acc = np.empty(N_POS)  # (V-15 ... V-17) the frame accelerations of q
    for i in range(N_WS):
        frame_acc[_YW + i] = a_y[_WS + i]
        frame_acc[_PW + i] = V * V * dkappa[_WS + i]
    for j in range(N_TR):
        frame_acc[_YT + j] = a_y[_T + j] + pv[P_ZT] * ddphi_T[j]
        frame_acc[_PT + j] = V * V * dkappa[_T + j]
    frame_acc[Q_YC] = a_y[ST_C] + pv[P_ZC] * ddphi_c
    frame_acc[Q_PC] = V * V * dkappa[ST_C]
    frame_acc[Q_FC] = -ddphi_c  # roll is measured from the (rolling) track plane
    pend = pv[P_MC] * a_z[ST_C] * pv[P_HCS]  # (V-17)
    return d0, dd0, frame_acc, a_y, a_z, ddphi_T, pend


# --------------------------------------------------------------- contact inputs (V-19)
@jitable
def held_constant_part(F, dF_dz, z_ref):
    """Constant part of a held input expanded about the state it was evaluated at
    (V-19): ``F + dF/dz (z - z_ref) = (F - dF/dz z_ref) + dF/dz z``."""
    return F - dF_dz * z_ref


@jitable
def contact_terms(Fy, Mz, Tspin, dFy_dvy, dMz_ddpsi, dTspin_domega, dFy_dy, y_ref, vy_ref,
                  dpsi_ref, omega_ref, T_drive):
    """The held contact inputs on the 4 wheelsets as terms of the equations (V-18, V-19).

    Returns ``(q_in0, spin0)``: the lateral forces and yaw moments as generalized forces
    on the 15 coordinates at zero own state (:func:`held_constant_part` about ``y_ref``,
    ``vy_ref``, ``dpsi_ref``; their derivatives act on the wheelsets' own coordinates),
    and the spin torques plus the drive torque at zero spin speed (about ``omega_ref``).
    """
    q_in0 = np.zeros(N_POS)
    spin0 = np.empty(N_WS)
    for i in range(N_WS):
        q_in0[_YW + i] = held_constant_part(held_constant_part(Fy[i], dFy_dvy[i], vy_ref[i]),
                                            dFy_dy[i], y_ref[i])
        q_in0[_PW + i] = held_constant_part(Mz[i], dMz_ddpsi[i], dpsi_ref[i])
        spin0[i] = held_constant_part(Tspin[i], dTspin_domega[i], omega_ref[i]) + T_drive
    return q_in0, spin0


@jitable
def spin_derivative(given, estimate):
    """``dT/dOmega`` of each wheelset: the contact's, or where it gives none (all zero)
    the estimate ``-2 f11 r_o^2 / V`` (V-19b)."""
    out = np.empty(N_WS)
    connected = False
    for i in range(N_WS):
        out[i] = given[i]
        connected = connected or given[i] != 0.0
    if not connected:
        for i in range(N_WS):
            out[i] = estimate
    return out


@jitable
def contact_step_limit(j_spin, j_vy, j_dpsi, j_y, pv):
    """Largest sub-step for the stiffness the contact derivatives add (V-22) [s].

    The rate derivatives add real modes with time constants ``I/|dT/dOmega|``,
    ``m_w/|dFy/dvy|``, ``I_wz/|dMz/ddpsi|``; ``dFy/dy`` adds an oscillation at
    ``sqrt(|dFy/dy|/m_w)``. The sub-step is kept below 2 time constants (RK4: 2.785)
    and below 2/omega (RK4 on the imaginary axis: 2.83). Arguments: the derivatives
    on the 4 wheelsets (zero: none).
    """
    js = jv = jp = ky = 0.0
    for i in range(N_WS):
        js, jv = max(js, abs(j_spin[i])), max(jv, abs(j_vy[i]))
        jp, ky = max(jp, abs(j_dpsi[i])), max(ky, abs(j_y[i]))
    lim = math.inf
    if js > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR * pv[P_IWY] / js)
    if jv > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR * pv[P_MW] / jv)
    if jp > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR * pv[P_IWZ] / jp)
    if ky > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR / math.sqrt(ky / pv[P_MW]))
    return lim


@jitable
def n_substeps(h, h_sub):
    """Number of equal sub-steps of at most ``h_sub`` in a step ``h`` (>= 1) (V-22)."""
    return max(1, math.ceil(h / h_sub * (1.0 - 1e-12)))


# --------------------------------------------------------- the affine step (V-24)
@jitable
def affine_system(A0_T, K, C, DT_neg, inv_m, I_wy, d0, dd0, frame_acc, pend, q_in0, dFy_dvy,
                  dMz_ddpsi, dFy_dy, spin0, dTspin_domega):
    """``A^T`` and ``b`` of the affine form of a step, ``xdot = A x + b + B m`` (V-24).

    ``A0_T``: the transposed state matrix of the linear element laws (friction rows
    zeroed, ``affine``), to which the held inputs add the contact derivatives
    on the wheelsets' own coordinates (V-19, each of size 4) and the pendulum moment
    (V-17); ``b`` is the elements' response
    to the curving offsets ``K d0 + C dd0``, the contact inputs' constant parts
    ``q_in0``, the frame accelerations and the spin torques ``spin0`` (V-14 ... V-18).
    Transposed: the kernels' derivative runs down its contiguous columns.
    """
    A_T = A0_T.copy()
    for i in range(N_WS):  # (V-19) on the diagonal: the wheelset's own coordinates
        y, psi = _YW + i, _PW + i
        A_T[y, N_POS + y] += inv_m[y] * dFy_dy[i]
        A_T[N_POS + y, N_POS + y] += inv_m[y] * dFy_dvy[i]
        A_T[N_POS + psi, N_POS + psi] += inv_m[psi] * dMz_ddpsi[i]
        A_T[_OMEGA + i, _OMEGA + i] += dTspin_domega[i] / I_wy  # (V-18)
    A_T[Q_FC, N_POS + Q_FC] += inv_m[Q_FC] * pend  # (V-17) pendulum moment
    Q0 = matvec(DT_neg, K * d0 + C * dd0, 0, N_POS)  # (V-14) the elements at the offsets
    b = np.zeros(N_STATES)
    rates = b[N_POS:2 * N_POS]  # (V-15 ... V-17) inv_m (Q0 + q_in0) - frame_acc, formed
    rates += Q0  # in place in the view: no temporary arrays, no copy into a slice
    rates += q_in0
    rates *= inv_m
    rates -= frame_acc
    for i in range(N_WS):
        b[_OMEGA + i] = spin0[i] / I_wy
    return A_T, b


@jitable
def damper_regime(m, T_o):
    """A truck's damper regime at the viscous moment ``m = c_o w_rel``: 0 in the band,
    +1 / -1 saturated at +T_o / -T_o (V-7, V-25)."""
    return int(m > T_o) - int(m < -T_o)


# ------------------------------------------------------ elements and outputs (§3.4-§3.7)
@jitable
def element_deflections(D, x, d0, dd0):
    """Deflections and their rates of the 18 element rows at state ``x`` (V-14):
    ``D q + d0``, ``D v + dd0``."""
    d, dd = matvec2(D, x[0:N_POS], x[N_POS:2 * N_POS])
    d += d0
    dd += dd0
    return d, dd


@jitable
def element_magnitudes(K, C, d, dd, c_o, T_o):
    """Force (moment) magnitude ``f`` of every element row with linear springs (V-5 ...
    V-9); the generalized forces are ``Q = -D^T f``.

    ``K d + C dd`` with each row's linear stiffness and damping (``eom.structure``:
    two springs per primary lateral and secondary lateral element, the pairs' rotational
    ``suspension.spring_pair_coefficients`` for the primary yaw and the
    secondary roll, the interaxle springs; zero on the friction rows), and the friction
    damper's clipped law (V-7). The hardening primaries (V-4) replace their rows
    (``eom``).
    """
    f = K * d + C * dd  # zero on the friction rows, which have no linear law
    f_fz = f[_FZ:_FZ + N_TR]  # a view, filled in place (compile time)
    f_fz -= friction_damper_moment(T_o, c_o, dd[_FZ:_FZ + N_TR])
    return f


#: each element row's output and the sign that makes it the force (moment) on the body
#: the output names (layout.OUTPUT_ROWS; V-5 ... V-9)
_ROW_OUTPUTS = ((ROW_PY, "F_py", -1.0), (ROW_PZ, "M_pz", -1.0), (ROW_SY, "F_sy", -1.0),
                (ROW_SX, "M_sx", -1.0), (ROW_FZ, "M_fz", -1.0), (ROW_B2, "M_b2", 1.0),
                (ROW_S2, "F_s2", 1.0))
_OUT_POS = np.zeros(N_ROWS, dtype=np.int64)
_OUT_SIGN = np.zeros(N_ROWS)
for _block, _name, _sign in _ROW_OUTPUTS:
    _OUT_POS[_block] = np.arange(OUT[_name].start, OUT[_name].stop)
    _OUT_SIGN[_block] = _sign


@jitable
def wheel_loads(x, d, f, acc_T, a_y, a_z, pv, Q_L, Q_R):
    """Track-normal load of each wheel, into ``Q_L``, ``Q_R`` [N] (V-20).

    Quasi-static roll balance of each truck with its two wheelsets about the track
    centreline at rail level (model.md §3.7) at state ``x``, with the element rows
    ``d`` (deflections), ``f`` (magnitudes) and the trucks' absolute lateral
    accelerations ``acc_T``.
    """
    a_zc = a_z[ST_C]
    for j in range(N_TR):
        t, y_T = _T + j, x[_YT + j]
        F_sy, M_sx = -f[_SY + j], -f[_SX + j]  # on the carbody
        y_att = y_T + d[_SY + j]  # the carbody attachment's lateral position
        M_truck = (pv[P_ZS] * F_sy - 0.5 * pv[P_MC] * a_zc * y_att - M_sx
                   + pv[P_ZT] * pv[P_MT] * acc_T[j] - pv[P_MT] * a_z[t] * y_T)  # (V-20a)
        for i in range(WS_PER_TRUCK * j, WS_PER_TRUCK * (j + 1)):  # (V-20b)
            s = _WS + i
            M_ws = (0.5 * M_truck + pv[P_RO] * pv[P_MW] * a_y[s]
                    - pv[P_MW] * a_z[s] * x[_YW + i])
            dQ = -M_ws / pv[P_A]
            N = pv[P_MW] * a_z[s] + 0.5 * pv[P_MT] * a_z[t] + 0.25 * pv[P_MC] * a_zc
            Q_L[i], Q_R[i] = 0.5 * (N + dQ), 0.5 * (N - dQ)


@jitable
def element_outputs(x, d, dd, f, d0, frame_acc, a_y, a_z, ddphi_T, DT_neg, inv_m, pv, out):
    """The element-force, steering and wheel-load outputs at state ``x``, into ``out``
    (layout ``layout.OUTPUT_ROWS``; V-5 ... V-12, V-20).

    ``d``, ``dd``, ``f``: the element rows at ``x`` (:func:`element_deflections`,
    :func:`element_magnitudes`); the track terms of :func:`track_terms`. The wheel
    loads take the trucks' lateral accelerations from the element forces alone: the
    contact inputs act on the wheelsets only and do not enter.
    """
    for r in range(N_ROWS):
        out[_OUT_POS[r]] = _OUT_SIGN[r] * f[r]
    acc_T = matvec(DT_neg, f, _YT, _YT + N_TR)  # (V-14) the elements' forces on the trucks
    for j in range(N_TR):
        r = _YT + j
        # (V-16a) relative acceleration plus the frame's: the truck's absolute one
        acc_T[j] = acc_T[j] * inv_m[r] - frame_acc[r] + a_y[_T + j] + pv[P_ZT] * ddphi_T[j]
        gamma = 0.0
        if pv[P_FORCED] != 0.0:  # (V-10) at the current state
            lead, trail = WS_PER_TRUCK * j, WS_PER_TRUCK * j + 1
            gamma = steering_offset(x[_YW + lead] + d0[_PY + lead],
                                    x[_YW + trail] + d0[_PY + trail], x[_YT + j],
                                    d0[_FZ + j], x[Q_PC], truck_sign(j), pv[P_B], pv[P_G])
        out[O_GAMMA + j] = gamma
        out[O_WREL + j] = dd[_FZ + j]
    wheel_loads(x, d, f, acc_T, a_y, a_z, pv, out[O_QL:O_QL + N_WS], out[O_QR:O_QR + N_WS])
