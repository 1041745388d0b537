"""Compiled kernels of the Vehicle's per-step path (model.md §3.8, V-22 ... V-25).

The same equations as the numpy implementation, which stays the documented
reference and the fallback without numba (``common/jit.py``):

* :func:`track_terms`: ``vehicle_eom.track_frame_terms`` (curving offsets V-2, V-3,
  V-8, V-10; frame accelerations V-13; pendulum term of V-17);
* :func:`affine_terms`: ``with_contact_terms`` (V-19) and ``vehicle_affine.affine_step``
  (the affine form of the step, V-24);
* :func:`substep_count`: ``vehicle_integrator.contact_step_limit`` and ``n_substeps``
  (V-22);
* :func:`advance`: the sub-steps of ``vehicle_integrator.rk4_advance_prepared`` with
  linear element laws (V-25) and the state bounds (V-23);
* :func:`output_terms`: ``element_forces_prepared`` and ``_wheel_loads`` (V-5 ... V-12,
  V-20) for the slave's outputs.

:func:`step` and :func:`output_terms` are the two entry points the slave calls (one call
each per communication step). Only for linear element laws (``structure(p).hardening``
False; the slave uses the numpy path otherwise). Scalar loops over the 4 wheelsets,
2 trucks and 34 states replace numpy's broadcasting: the numpy path's cost is the
number of calls on small arrays, not the arithmetic. The results equal the numpy
path's to rounding (``tests/unit/test_vehicle_kernels.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..common.jit import njit
from .vehicle_affine import _constant_part
from .vehicle_eom import (
    N_POS,
    N_ROWS,
    N_STATES,
    ROW_B2,
    ROW_FZ,
    ROW_PY,
    ROW_PZ,
    ROW_S2,
    ROW_SX,
    ROW_SY,
    STATE_BOUNDS,
    structure,
)
from .vehicle_integrator import CONTACT_STEP_FACTOR
from .vehicle_params import G0, VehicleParams

#: the held input rows of the Vehicle, in the order of the kernels' input array ``u``
#: (the order of the variable table, so the slave passes a view of its flat array)
INPUT_ROWS = (("Fy_ws", 4), ("Mz_ws", 4), ("Tspin_ws", 4), ("kappa", 7), ("dkappa_ds", 7),
              ("phi_se", 7), ("dphi_se_ds", 7), ("dFy_dvy_ws", 4), ("dMz_ddpsi_ws", 4),
              ("dTspin_domega_ws", 4), ("dFy_dy_ws", 4))
_U_FY, _U_MZ, _U_TS, _U_K, _U_DK, _U_PH, _U_DPH, _U_JV, _U_JP, _U_JS, _U_JY = (
    0, 4, 8, 12, 19, 26, 33, 40, 44, 48, 52)
N_INPUTS = 56

#: the outputs :func:`outputs` writes, in the order of its output array
OUTPUT_ROWS = (("Q_L", 4), ("Q_R", 4), ("F_py", 4), ("M_pz", 4), ("F_sy", 2), ("M_sx", 2),
               ("M_fz", 2), ("M_b2", 2), ("F_s2", 2), ("gamma_b", 2), ("w_rel_T", 2))
N_OUTPUTS = 30

# the scalar parameters the kernels read, positions in KernelModel.pv
(_B, _LS, _HCS, _ZT, _ZC, _ZS, _MW, _MT, _MC, _IWY, _IWZ, _G, _FORCED, _CO, _TO, _RO,
 _A) = range(17)
# first row of each block of the 18 element rows
_PY, _PZ, _SY, _SX, _FZ, _B2, _S2 = (r.start for r in (ROW_PY, ROW_PZ, ROW_SY, ROW_SX, ROW_FZ,
                                                       ROW_B2, ROW_S2))


@dataclass(frozen=True)
class KernelModel:
    """The arrays of one parameter set the kernels read (built once, :meth:`of`); the
    kernels take them as the plain tuple :meth:`arrays` (argument ``m``)."""

    A0_T: np.ndarray  # (34, 34) transpose of the linear element-law state matrix (V-24)
    W: np.ndarray  # (2, 34) relative yaw rate rows of the friction damper (V-7)
    B: np.ndarray  # (34, 2) accelerations of a unit friction moment
    K: np.ndarray  # (18,) linear stiffness of each row, friction rows zeroed
    C: np.ndarray  # (18,) linear damping of each row, friction rows zeroed
    D: np.ndarray  # (18, 15) deflection rows (V-14)
    DT_neg: np.ndarray  # (15, 18) -D^T
    inv_m: np.ndarray  # (15,) inverse masses and inertias
    xw: np.ndarray  # (4,) wheelset x in its truck frame
    xT: np.ndarray  # (2,) truck x in the carbody frame
    bounds: np.ndarray  # (34,) the state bounds (V-23)
    pv: np.ndarray  # the scalar parameters (positions _B ... _A)

    @classmethod
    def of(cls, p: VehicleParams) -> KernelModel:
        """From the numpy path's own constant matrices (``structure``, ``_constant_part``)."""
        st, const = structure(p), _constant_part(p)
        if st.hardening:
            raise ValueError("vehicle kernels: the hardening primary springs are not affine")
        pv = np.array([p.b, p.l_s, p.h_cs, p.z_T, p.z_c, p.z_s, p.m_w, p.m_T, p.m_c, p.I_wy,
                       p.I_wz, p.G, float(p.forced), p.c_o, p.T_o, p.r_o, p.a], dtype=float)
        return cls(A0_T=np.ascontiguousarray(const.A.T), W=const.W.copy(), B=const.B.copy(),
                   K=const.K.copy(), C=const.C.copy(), D=st.D.copy(),
                   DT_neg=np.ascontiguousarray(st.DT_neg), inv_m=st.inv_m.copy(),
                   xw=st.xw.copy(), xT=st.xT.copy(), bounds=STATE_BOUNDS.copy(), pv=pv)

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The fields in order, as the kernels' argument ``m``.

        A plain tuple, not a NamedTuple: numba's dispatcher would give the class of
        this module and that of an FMU's copy of it (both loaded in one process: an
        in-process slave and Vehicle.fmu) the same fingerprint and fall back to its
        slow argument typing, about 40 us per call.
        """
        return tuple(getattr(self, f.name) for f in fields(self))


@njit
def _steering_offset(Y_l, Y_t, y_T, dtheta_Tc, psi_c, sign, b, G):
    """One truck's ``vehicle_steering.steering_offset`` (V-10)."""
    beta = (Y_l - Y_t) / (2.0 * b) + dtheta_Tc - psi_c
    dbar = 0.5 * (Y_l + Y_t) - y_T
    return sign * 2.0 * G * beta + 2.0 * (G + 1.0) / b * dbar


@njit
def track_terms(u, V, m):
    """The terms of the track geometry inputs (``vehicle_eom.track_frame_terms``).

    Returns ``(d0, dd0, frame_acc, a_y, a_z, ddphi_T, pend)``: the curving offsets of
    the 18 element deflections and their rates (V-2, V-3, V-8, V-10), the frame
    accelerations of the 15 positions (V-13), lateral and track-normal accelerations
    at the 7 stations, the trucks' track roll accelerations and the carbody's
    pendulum stiffness ``m_c a_z h_cs`` (V-17).
    """
    _, _, _, _, _, _, _, _, xw, xT, _, pv = m
    b = pv[_B]
    k, dk = u[_U_K:_U_K + 7], u[_U_DK:_U_DK + 7]
    ph, dph = u[_U_PH:_U_PH + 7], u[_U_DPH:_U_DPH + 7]
    d0 = np.zeros(N_ROWS)
    dd0 = np.zeros(N_ROWS)
    dth_w = np.empty(4)
    Yp = np.empty(4)
    for i in range(4):  # (V-2) wheelset station relative to its truck station
        kT, dkT = k[4 + i // 2], dk[4 + i // 2]
        dth_w[i] = xw[i] * (k[i] + kT) / 2.0
        Yp[i] = xw[i] * xw[i] * (2.0 * kT + k[i]) / 6.0
        d0[_PY + i], dd0[_PY + i] = Yp[i], V * xw[i] * xw[i] * (2.0 * dkT + dk[i]) / 6.0
        d0[_PZ + i], dd0[_PZ + i] = dth_w[i], V * xw[i] * (dk[i] + dkT) / 2.0
    ddphi_T = np.empty(2)
    for j in range(2):
        lead, trail = 2 * j, 2 * j + 1
        # (V-3) truck station relative to the carbody station
        dth_T = xT[j] * (k[4 + j] + k[6]) / 2.0
        d0[_SY + j] = -(xT[j] * xT[j] * (2.0 * k[6] + k[4 + j]) / 6.0)
        dd0[_SY + j] = -(V * xT[j] * xT[j] * (2.0 * dk[6] + dk[4 + j]) / 6.0)
        d0[_SX + j] = ph[4 + j] - ph[6]  # (V-8) track twist, truck to carbody station
        dd0[_SX + j] = -V * (dph[6] - dph[4 + j])
        d0[_FZ + j], dd0[_FZ + j] = dth_T, V * xT[j] * (dk[4 + j] + dk[6]) / 2.0
        gamma0 = 0.0
        if pv[_FORCED] != 0.0:  # (V-10) steering offset of the centred vehicle
            gamma0 = _steering_offset(Yp[lead], Yp[trail], 0.0, dth_T, 0.0,
                                      1.0 - 2.0 * j, b, pv[_G])
        d0[_B2 + j] = dth_w[lead] - dth_w[trail] - gamma0
        d0[_S2 + j] = Yp[lead] - Yp[trail] - b * (dth_w[lead] + dth_w[trail])
        ddphi_T[j] = V * V * (dph[lead] - dph[trail]) / (2.0 * b)
    # (V-13) lateral unbalance, track-normal acceleration, frame yaw and roll accelerations
    a_y = np.empty(7)
    a_z = np.empty(7)
    for s in range(7):
        c, sn = math.cos(ph[s]), math.sin(ph[s])
        a_y[s] = V * V * k[s] * c - G0 * sn
        a_z[s] = G0 * c + V * V * k[s] * sn
    ddphi_c = V * V * (dph[4] - dph[5]) / (2.0 * pv[_LS])
    frame_acc = np.empty(N_POS)
    for i in range(4):
        frame_acc[i], frame_acc[4 + i] = a_y[i], V * V * dk[i]
    for j in range(2):
        frame_acc[8 + j] = a_y[4 + j] + pv[_ZT] * ddphi_T[j]
        frame_acc[10 + j] = V * V * dk[4 + j]
    frame_acc[12] = a_y[6] + pv[_ZC] * ddphi_c
    frame_acc[13] = V * V * dk[6]
    frame_acc[14] = -ddphi_c  # roll is measured from the (rolling) track plane
    pend = pv[_MC] * a_z[6] * pv[_HCS]
    return d0, dd0, frame_acc, a_y, a_z, ddphi_T, pend


@njit
def affine_terms(x, u, V, T_drive, spin_estimate, m):
    """The affine form of the step (V-24) for the held inputs ``u`` expanded about ``x``.

    ``with_contact_terms`` (V-19: the held contact inputs corrected by their optional
    derivatives about the step's start state; an all-zero ``dTspin_domega`` replaced by
    ``spin_estimate``, V-19b) and ``affine_step``. Returns ``(A_T, b, w0, lim)``: the
    transposed state matrix, the constant term, the damper rows' offset rates and the
    largest sub-step of the contact derivatives (``contact_step_limit``, V-22).
    """
    A0_T, _, _, K, C, _, DT_neg, im, _, _, _, pv = m
    d0, dd0, frame_acc, _, _, _, pend = track_terms(u, V, m)
    A_T = A0_T.copy()
    b = np.zeros(N_STATES)
    js = u[_U_JS:_U_JS + 4].copy()
    if not js.any():
        js[:] = spin_estimate  # (V-19b)
    q_in0 = np.zeros(N_POS)
    jy = jp = kp = js_max = 0.0
    for i in range(4):
        jv_i, jpsi_i, jy_i = u[_U_JV + i], u[_U_JP + i], u[_U_JY + i]
        q_in0[i] = u[_U_FY + i] - jv_i * x[15 + i] - jy_i * x[i]  # (V-19)
        q_in0[4 + i] = u[_U_MZ + i] - jpsi_i * x[19 + i]
        A_T[i, 15 + i] += im[i] * jy_i  # dF/dy
        A_T[15 + i, 15 + i] += im[i] * jv_i  # dF/dv
        A_T[19 + i, 19 + i] += im[4 + i] * jpsi_i
        A_T[30 + i, 30 + i] += js[i] / pv[_IWY]  # (V-18) spin torque derivative
        b[30 + i] = (u[_U_TS + i] - js[i] * x[30 + i] + T_drive) / pv[_IWY]
        jy, jp = max(jy, abs(jv_i)), max(jp, abs(jpsi_i))
        kp, js_max = max(kp, abs(jy_i)), max(js_max, abs(js[i]))
    A_T[14, 15 + 14] += im[14] * pend  # (V-17) pendulum moment
    f0 = K * d0 + C * dd0
    for r in range(N_POS):
        s = 0.0
        for e in range(N_ROWS):
            s += DT_neg[r, e] * f0[e]
        b[N_POS + r] = im[r] * (s + q_in0[r]) - frame_acc[r]
    # (V-22) the stiffness the contact derivatives add
    lim = math.inf
    if js_max > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR * pv[_IWY] / js_max)
    if jy > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR * pv[_MW] / jy)
    if jp > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR * pv[_IWZ] / jp)
    if kp > 0.0:
        lim = min(lim, CONTACT_STEP_FACTOR / math.sqrt(kp / pv[_MW]))
    return A_T, b, dd0[_FZ:_FZ + 2].copy(), lim


@njit
def substep_count(h, h_sub, lim):
    """``vehicle_integrator.n_substeps(h, min(h_sub, lim))`` (V-22)."""
    return max(1, math.ceil(h / min(h_sub, lim) * (1.0 - 1e-12)))


#: the damper law of a derivative: clipped (V-24) or one frozen regime per truck (V-25)
CLIPPED = 2


@njit
def _regime(W, w0, c_o, T_o, y, j):
    """Truck j's damper regime at ``y``: 0 in the viscous band, +1 / -1 saturated at
    +T_o / -T_o (``AffineStep.regime``)."""
    s = 0.0
    for k in range(y.shape[0]):
        s += W[j, k] * y[k]
    m_j = c_o * (s + w0[j])
    return int(m_j > T_o) - int(m_j < -T_o)


@njit
def _derivative(A_T, b, W, w0, B, c_o, T_o, y, r0, r1, out):
    """``out = A y + b + B m`` (V-24) with ``m_j = clip(c_o (W_j y + w0_j), -T_o, T_o)``
    (``r0 == CLIPPED``) or with truck j's regime ``r_j`` frozen: ``c_o (W_j y + w0_j)`` in
    the band (0), ``r_j T_o`` saturated (V-25)."""
    n = y.shape[0]
    m0 = m1 = 0.0
    for k in range(n):
        m0 += W[0, k] * y[k]
        m1 += W[1, k] * y[k]
    m0, m1 = c_o * (m0 + w0[0]), c_o * (m1 + w0[1])
    if r0 == CLIPPED:
        m0, m1 = min(max(m0, -T_o), T_o), min(max(m1, -T_o), T_o)
    else:
        m0 = m0 if r0 == 0 else r0 * T_o
        m1 = m1 if r1 == 0 else r1 * T_o
    for i in range(n):
        out[i] = 0.0
    for k in range(n):  # column by column: contiguous in A_T, vectorizes
        yk = y[k]
        for i in range(n):
            out[i] += A_T[k, i] * yk
    for i in range(n):
        out[i] = out[i] + b[i] + (B[i, 0] * m0 + B[i, 1] * m1)


@njit
def _rk4_step(A_T, b, W, w0, B, c_o, T_o, y, h, r0, r1, ks, y_new):
    """One classical RK4 step of size h from y into ``y_new`` (``vehicle_integrator._rk4_step``;
    ``ks``: (5, n) work rows for k1 ... k4 and the stage state)."""
    n = y.shape[0]
    k1, k2, k3, k4, z = ks[0], ks[1], ks[2], ks[3], ks[4]
    _derivative(A_T, b, W, w0, B, c_o, T_o, y, r0, r1, k1)
    for i in range(n):
        z[i] = y[i] + 0.5 * h * k1[i]
    _derivative(A_T, b, W, w0, B, c_o, T_o, z, r0, r1, k2)
    for i in range(n):
        z[i] = y[i] + 0.5 * h * k2[i]
    _derivative(A_T, b, W, w0, B, c_o, T_o, z, r0, r1, k3)
    for i in range(n):
        z[i] = y[i] + h * k3[i]
    _derivative(A_T, b, W, w0, B, c_o, T_o, z, r0, r1, k4)
    for i in range(n):
        y_new[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def advance(A_T, b, W, w0, B, c_o, T_o, x, hh, n, bounds):
    """``n`` RK4 sub-steps of size ``hh`` of ``xdot = A x + b + B clip(c_o (W x + w0))``
    from ``x`` (V-24, V-25), as ``rk4_advance_prepared`` with linear element laws.

    Each sub-step starts in the damper regimes of its start state and integrates them
    frozen (RK4 of the linear system, which the numpy path applies as the map
    ``P x + q``); if the regimes at its end differ, the sub-step is redone with the
    clipped RK4 stages. After every sub-step the state is tested against ``bounds``
    (V-23; NaN fails).

    Returns ``(y, k)``: the state after the last sub-step, or after sub-step ``k``, the
    first out of bounds (``k = -1``: none; the caller raises the error).
    """
    N = x.shape[0]
    ks = np.empty((5, N))
    y, y_new = x.copy(), np.empty(N)
    r0, r1 = _regime(W, w0, c_o, T_o, y, 0), _regime(W, w0, c_o, T_o, y, 1)
    for k in range(n):
        _rk4_step(A_T, b, W, w0, B, c_o, T_o, y, hh, r0, r1, ks, y_new)
        e0, e1 = _regime(W, w0, c_o, T_o, y_new, 0), _regime(W, w0, c_o, T_o, y_new, 1)
        if e0 != r0 or e1 != r1:  # across a regime boundary: the clipped stages
            _rk4_step(A_T, b, W, w0, B, c_o, T_o, y, hh, CLIPPED, CLIPPED, ks, y_new)
            e0, e1 = _regime(W, w0, c_o, T_o, y_new, 0), _regime(W, w0, c_o, T_o, y_new, 1)
        y, y_new = y_new, y
        r0, r1 = e0, e1
        for i in range(N):
            if not abs(y[i]) <= bounds[i]:
                return y, k
    return y, -1


@njit
def step(x, x_ref, h, h_sub, u, V, T_drive, spin_estimate, m):
    """The state after one communication step ``h`` from ``x`` with the inputs ``u``
    (layout :data:`INPUT_ROWS`) held: :func:`affine_terms`, :func:`substep_count` and
    :func:`advance` (V-22 ... V-25). ``x_ref``: the state about which the held contact
    inputs are expanded (V-19; ``x`` itself unless the contact gives the state it
    evaluated them at).

    Returns ``(y, n, k)``: the new state, the number of sub-steps and the first
    sub-step out of bounds (-1: none; then ``y`` is the state after it).
    """
    _, W, B, _, _, _, _, _, _, _, bounds, pv = m
    A_T, b, w0, lim = affine_terms(x_ref, u, V, T_drive, spin_estimate, m)
    n = substep_count(h, h_sub, lim)
    y, k = advance(A_T, b, W, w0, B, pv[_CO], pv[_TO], x, h / n, n, bounds)
    return y, n, k


@njit
def output_terms(x, u, V, m, out):
    """The element-force and wheel-load outputs at state ``x`` for the track inputs of
    ``u`` (``element_forces_prepared`` with the track frame terms only), into ``out``
    (layout :data:`OUTPUT_ROWS`).

    Element rows ``f = k d + c dd`` with the friction rows ``clip(c_o dd, -T_o, T_o)``
    (V-5 ... V-9), the steering offset (V-10) and the wheel loads (V-20) from the
    trucks' lateral accelerations, in which the contact inputs do not enter.
    """
    _, _, _, K, C, D, DT_neg, inv_m, _, _, _, pv = m
    d0, dd0, frame_acc, a_y, a_z, ddphi_T, _ = track_terms(u, V, m)
    d = np.empty(N_ROWS)
    dd = np.empty(N_ROWS)
    f = np.empty(N_ROWS)
    for r in range(N_ROWS):
        s = sd = 0.0
        for c in range(N_POS):
            s += D[r, c] * x[c]
            sd += D[r, c] * x[N_POS + c]
        d[r], dd[r] = s + d0[r], sd + dd0[r]
        f[r] = K[r] * d[r] + C[r] * dd[r]
    for j in range(2):  # (V-7) friction damper
        f[_FZ + j] = min(max(pv[_CO] * dd[_FZ + j], -pv[_TO]), pv[_TO])
    # (V-20a) each truck's roll balance, with its absolute lateral acceleration
    a_z_c = a_z[6]
    M_truck = np.empty(2)
    for j in range(2):
        Q = 0.0
        for e in range(N_ROWS):
            Q += DT_neg[8 + j, e] * f[e]
        acc_T = Q * inv_m[8 + j] - frame_acc[8 + j] + a_y[4 + j] + pv[_ZT] * ddphi_T[j]
        y_T = x[8 + j]
        y_att = y_T + d[_SY + j]
        M_truck[j] = (pv[_ZS] * -f[_SY + j] - 0.5 * pv[_MC] * a_z_c * y_att + f[_SX + j]
                      + pv[_ZT] * pv[_MT] * acc_T - pv[_MT] * a_z[4 + j] * y_T)
    for i in range(4):  # (V-20b)
        j = i // 2
        M_ws = (0.5 * M_truck[j] + pv[_RO] * pv[_MW] * a_y[i]
                - pv[_MW] * a_z[i] * x[i])
        dQ = -M_ws / pv[_A]
        N = pv[_MW] * a_z[i] + 0.5 * pv[_MT] * a_z[4 + j] + 0.25 * pv[_MC] * a_z_c
        out[i], out[4 + i] = 0.5 * (N + dQ), 0.5 * (N - dQ)
        out[8 + i], out[12 + i] = -f[_PY + i], -f[_PZ + i]
    for j in range(2):
        gamma = 0.0
        if pv[_FORCED] != 0.0:  # (V-10) at the current state
            lead, trail = 2 * j, 2 * j + 1
            gamma = _steering_offset(x[lead] + d0[_PY + lead], x[trail] + d0[_PY + trail],
                                     x[8 + j], d0[_FZ + j], x[13], 1.0 - 2.0 * j, pv[_B],
                                     pv[_G])
        out[16 + j], out[18 + j], out[20 + j] = -f[_SY + j], -f[_SX + j], -f[_FZ + j]
        out[22 + j], out[24 + j] = f[_B2 + j], f[_S2 + j]
        out[26 + j], out[28 + j] = gamma, dd[_FZ + j]
