"""Compiled kernels of the Vehicle's per-step path (model.md §3.8, V-22 ... V-25).

The kernels compile the formulas the numpy implementation runs as plain Python
(:mod:`terms`, with the element laws of :mod:`suspension` and the
steering law of :mod:`steering`; ``common/jit.py``), from the raw input
array (layout ``layout.INPUT_ROWS``) and the arrays of one parameter set
(:class:`KernelModel`):

* :func:`affine_terms`: the track terms, the held contact inputs (V-19, V-19b),
  the affine form of the step (V-24) and the sub-step limit of the contact
  derivatives (V-22), as ``eom.frame_terms``, ``affine.affine_step``
  and ``integrator.contact_step_limit`` assemble them;
* :func:`advance`: the RK4 sub-steps of ``integrator.rk4_advance_prepared``
  with linear element laws (V-25) and the state bounds (V-23);
* :func:`step` and :func:`output_terms`, the two entry points the slave calls (one
  call each per communication step); the outputs are ``terms.element_outputs``
  (V-5 ... V-12, V-20).

Written twice on purpose, the sub-step: the numpy path applies a frozen-regime
sub-step as the matrix map ``P x + q`` (``AffineStep.rk4_map``; a step of 5
sub-steps costs 145 us that way against 235 us as RK4 stages of numpy calls),
while compiled, building ``P`` (three 34x34 products, 22 us) costs more than the 20
stage derivatives it replaces, which :func:`_derivative` runs down the contiguous
columns of ``A^T`` (0.28 us each against 0.73 us for numba's ``A @ y``).

Only for linear element laws (``structure(p).hardening`` False; the slave uses the
numpy path otherwise). The results equal the numpy path's to rounding
(``tests/unit/test_vehicle_kernels.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..common.jit import njit
from .affine import parameter_matrices
from .eom import STATE_BOUNDS, structure
from .layout import INPUT_ROWS as INPUT_ROWS  # the slave's and tests' names
from .layout import N_OUTPUTS as N_OUTPUTS
from .layout import (
    N_STATIONS,
    N_TR,
    N_WS,
    P_CO,
    P_IWY,
    P_TO,
    ROW_FZ,
    STATE,
    U_DK,
    U_DPH,
    U_FY,
    U_JP,
    U_JS,
    U_JV,
    U_JY,
    U_K,
    U_MZ,
    U_PH,
    U_TS,
)
from .layout import OUTPUT_ROWS as OUTPUT_ROWS
from .parameter_set import VehicleParams
from .suspension import friction_damper_moment
from .terms import (
    affine_system,
    contact_step_limit,
    contact_terms,
    damper_regime,
    element_deflections,
    element_magnitudes,
    element_outputs,
    n_substeps,
    spin_derivative,
    track_terms,
)

_X_Y, _X_VY, _X_DPSI, _X_OMEGA = (STATE[n].start for n in ("y_ws", "vy_ws", "dpsi_ws",
                                                            "omega_ws"))
_FZ = ROW_FZ.start


@dataclass(frozen=True)
class KernelModel:
    """The arrays of one parameter set the kernels read (built once, :meth:`of`); the
    kernels take them as the plain tuple :meth:`arrays` (argument ``m``, fields by the
    positions ``_M_*``)."""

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
    pv: np.ndarray  # the scalar parameters (layout.PARAMETERS)

    @classmethod
    def of(cls, p: VehicleParams) -> KernelModel:
        """From the numpy path's own constant matrices (``structure``, ``parameter_matrices``)."""
        st, const = structure(p), parameter_matrices(p)
        if st.hardening:
            raise ValueError("vehicle kernels: the hardening primary springs are not affine")
        return cls(A0_T=const.A_T.copy(), W=const.W.copy(), B=const.B.copy(),
                   K=const.K.copy(), C=const.C.copy(), D=st.D.copy(),
                   DT_neg=np.ascontiguousarray(st.DT_neg), inv_m=st.inv_m.copy(),
                   xw=st.xw.copy(), xT=st.xT.copy(), bounds=STATE_BOUNDS.copy(),
                   pv=st.pv.copy())

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The fields in order, as the kernels' argument ``m``.

        A plain tuple, not a NamedTuple: numba's dispatcher would give the class of
        this module and that of an FMU's copy of it (both loaded in one process: an
        in-process slave and Vehicle.fmu) the same fingerprint and fall back to its
        slow argument typing, about 40 us per call.
        """
        return tuple(getattr(self, f.name) for f in fields(self))


_FIELD = {f.name: i for i, f in enumerate(fields(KernelModel))}
_M_A0T, _M_W, _M_B, _M_K, _M_C, _M_D, _M_DTN, _M_IM, _M_XW, _M_XT, _M_BOUNDS, _M_PV = (
    _FIELD[n] for n in ("A0_T", "W", "B", "K", "C", "D", "DT_neg", "inv_m", "xw", "xT",
                        "bounds", "pv"))


@njit
def affine_terms(x, u, V, T_drive, spin_estimate, m):
    """The affine form of the step (V-24) for the held inputs ``u`` expanded about ``x``.

    The track terms, the held contact inputs corrected by their optional derivatives
    about ``x`` (``contact_terms``, V-19; an all-zero ``dTspin_domega`` replaced by
    ``spin_estimate``, V-19b), then ``affine_system``. Returns ``(A_T, b, w0, lim)``: the
    transposed state matrix, the constant term, the damper rows' offset rates and the
    largest sub-step of the contact derivatives (``contact_step_limit``, V-22).
    """
    pv = m[_M_PV]
    d0, dd0, frame_acc, _, _, _, pend = track_terms(
        u[U_K:U_K + N_STATIONS], u[U_DK:U_DK + N_STATIONS], u[U_PH:U_PH + N_STATIONS],
        u[U_DPH:U_DPH + N_STATIONS], V, m[_M_XW], m[_M_XT], pv)
    j_spin = spin_derivative(u[U_JS:U_JS + N_WS], spin_estimate)
    j_vy, j_dpsi, j_y = u[U_JV:U_JV + N_WS], u[U_JP:U_JP + N_WS], u[U_JY:U_JY + N_WS]
    q_in0, spin0 = contact_terms(
        u[U_FY:U_FY + N_WS], u[U_MZ:U_MZ + N_WS], u[U_TS:U_TS + N_WS], j_vy, j_dpsi, j_spin,
        j_y, x[_X_Y:_X_Y + N_WS], x[_X_VY:_X_VY + N_WS], x[_X_DPSI:_X_DPSI + N_WS],
        x[_X_OMEGA:_X_OMEGA + N_WS], T_drive)
    A_T, b = affine_system(m[_M_A0T], m[_M_K], m[_M_C], m[_M_DTN], m[_M_IM], pv[P_IWY], d0,
                           dd0, frame_acc, pend, q_in0, j_vy, j_dpsi, j_y, spin0, j_spin)
    lim = contact_step_limit(j_spin, j_vy, j_dpsi, j_y, pv)
    return A_T, b, dd0[_FZ:_FZ + N_TR].copy(), lim


#: the damper law of a derivative: clipped (V-24) or one frozen regime per truck (V-25)
CLIPPED = 2


@njit
def _regimes(W, w0, c_o, T_o, y):
    """The two trucks' damper regimes at ``y`` (``terms.damper_regime``)."""
    s0 = s1 = 0.0
    for k in range(y.shape[0]):
        s0 += W[0, k] * y[k]
        s1 += W[1, k] * y[k]
    return damper_regime(c_o * (s0 + w0[0]), T_o), damper_regime(c_o * (s1 + w0[1]), T_o)


@njit
def _derivative(A_T, b, W, w0, B, c_o, T_o, y, r0, r1, out):
    """``out = A y + b + B m`` (V-24) with ``m_j = -M_fz`` of the friction law at
    ``W_j y + w0_j`` (``r0 == CLIPPED``) or with truck j's regime ``r_j`` frozen:
    ``c_o (W_j y + w0_j)`` in the band (0), ``r_j T_o`` saturated (V-25)."""
    n = y.shape[0]
    w0_rel = w1_rel = 0.0
    for k in range(n):
        w0_rel += W[0, k] * y[k]
        w1_rel += W[1, k] * y[k]
    w0_rel, w1_rel = w0_rel + w0[0], w1_rel + w0[1]
    if r0 == CLIPPED:
        m0 = -friction_damper_moment(T_o, c_o, w0_rel)
        m1 = -friction_damper_moment(T_o, c_o, w1_rel)
    else:
        m0 = c_o * w0_rel if r0 == 0 else r0 * T_o
        m1 = c_o * w1_rel if r1 == 0 else r1 * T_o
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
    """One classical RK4 step of size h from y into ``y_new`` (``integrator._rk4_step``;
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
    clipped = np.int64(CLIPPED)  # an int64, not a literal: one specialization of _rk4_step
    r0, r1 = _regimes(W, w0, c_o, T_o, y)
    for k in range(n):
        _rk4_step(A_T, b, W, w0, B, c_o, T_o, y, hh, r0, r1, ks, y_new)
        e0, e1 = _regimes(W, w0, c_o, T_o, y_new)
        if e0 != r0 or e1 != r1:  # across a regime boundary: the clipped stages
            _rk4_step(A_T, b, W, w0, B, c_o, T_o, y, hh, clipped, clipped, ks, y_new)
            e0, e1 = _regimes(W, w0, c_o, T_o, y_new)
        y, y_new = y_new, y
        r0, r1 = e0, e1
        for i in range(N):
            if not abs(y[i]) <= bounds[i]:
                return y, k
    return y, -1


@njit
def step(x, x_ref, h, h_sub, u, V, T_drive, spin_estimate, m):
    """The state after one communication step ``h`` from ``x`` with the inputs ``u``
    (layout ``INPUT_ROWS``) held: :func:`affine_terms`, the sub-step count
    (``terms.n_substeps``) and :func:`advance` (V-22 ... V-25). ``x_ref``: the
    state about which the held contact inputs are expanded (V-19; ``x`` itself unless
    the contact gives the state it evaluated them at).

    Returns ``(y, n, k)``: the new state, the number of sub-steps and the first
    sub-step out of bounds (-1: none; then ``y`` is the state after it).
    """
    pv = m[_M_PV]
    A_T, b, w0, lim = affine_terms(x_ref, u, V, T_drive, spin_estimate, m)
    n = n_substeps(h, min(h_sub, lim))
    y, k = advance(A_T, b, m[_M_W], w0, m[_M_B], pv[P_CO], pv[P_TO], x, h / n, n,
                   m[_M_BOUNDS])
    return y, n, k


@njit
def output_terms(x, u, V, m, out):
    """The element-force and wheel-load outputs at state ``x`` for the track inputs of
    ``u``, into ``out`` (layout ``OUTPUT_ROWS``): ``terms.element_outputs``
    of the element rows (V-5 ... V-12, V-20), as ``eom.output_array`` with the
    track frame terms only (the contact inputs do not enter).
    """
    pv = m[_M_PV]
    d0, dd0, frame_acc, a_y, a_z, ddphi_T, _ = track_terms(
        u[U_K:U_K + N_STATIONS], u[U_DK:U_DK + N_STATIONS], u[U_PH:U_PH + N_STATIONS],
        u[U_DPH:U_DPH + N_STATIONS], V, m[_M_XW], m[_M_XT], pv)
    d, dd = element_deflections(m[_M_D], x, d0, dd0)
    f = element_magnitudes(m[_M_K], m[_M_C], d, dd, pv[P_CO], pv[P_TO])
    element_outputs(x, d, dd, f, d0, frame_acc, a_y, a_z, ddphi_T, m[_M_DTN], m[_M_IM],
                    pv, out)


#: positions in the ``pos`` array of :func:`state_outputs`: the first station output,
#: the speed output, the first of the gamma_s outputs and their number
POS_STATION, POS_SPEED, POS_GAMMA_S, N_GAMMA_S = range(4)


@njit
def state_outputs(flat, x, state_pos, pos, stations0, s_lead, V):
    """The outputs of the state and time alone into the slave's flat array ``flat``:
    the stations ``s_lead + stations0`` (V-1), the speed, every state at its output
    position ``state_pos`` and the steering angles ``gamma_s`` (0)."""
    for i in range(stations0.shape[0]):
        flat[pos[POS_STATION] + i] = s_lead + stations0[i]
    flat[pos[POS_SPEED]] = V
    for i in range(x.shape[0]):
        flat[state_pos[i]] = x[i]
    for i in range(pos[N_GAMMA_S]):
        flat[pos[POS_GAMMA_S] + i] = 0.0


@njit
def all_outputs(flat, x, state_pos, pos, stations0, s_lead, V, u, m, out, out_pos):
    """Every output at state ``x``, one call: :func:`state_outputs`, then
    :func:`output_terms` into ``out`` and from there to the flat positions ``out_pos``."""
    state_outputs(flat, x, state_pos, pos, stations0, s_lead, V)
    output_terms(x, u, V, m, out)
    for i in range(out.shape[0]):
        flat[out_pos[i]] = out[i]
