"""Equations of motion of the 34 vehicle body states (model.md §3, equations V-1 ... V-20).

State vector ``x`` (SI units), see :data:`STATE_NAMES` (layout: ``layout``):

=========  ==============================================================
0:4        y_w      wheelset lateral displacements [m]
4:8        psi_w    wheelset yaw angles (angles of attack) [rad]
8:10       y_T      truck lateral displacements [m]
10:12      psi_T    truck yaw angles [rad]
12,13,14   y_c, psi_c, phi_c  carbody lateral [m], yaw [rad], roll [rad]
15:30      the rates of 0:15, same order [m/s, rad/s]
30:34      Omega    wheelset spin speeds [rad/s]
=========  ==============================================================

Every displacement is measured in the track-following frame at the body's own
station (model.md §0): ``y`` from the centreline, ``psi`` from the local tangent,
``phi_c`` from the track plane. Stations: wheelsets 1..4, truck 1, truck 2, carbody.

:func:`derivatives` is pure and imports only numpy, so the in-process reference
solver integrates exactly the equations the FMU integrates. The per-step formulas
(track terms, contact terms, element laws, wheel loads) are those of
:mod:`terms`, which the compiled kernels run too.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .layout import (
    COORDINATES,
    N_OUTPUTS,
    N_POS,
    N_ROWS,
    N_STATES,
    N_STATIONS,
    N_TR,
    N_WS,
    OUT,
    PARAMETERS,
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
    STATE,
    STATE_NAMES,
    WS_PER_TRUCK,
    X_OMEGA,
)
from .parameter_set import VehicleParams
from .steering import steering_offset_gradient, truck_sign
from .suspension import (
    spring_damper_force,
    spring_pair_coefficients,
    yaw_spring_pair_moment,
)
from .terms import (
    contact_terms,
    element_deflections,
    element_magnitudes,
    element_outputs,
    track_terms,
)

#: the state's blocks, by the names of the interface (``layout.STATE``)
SL_YW, SL_PW, SL_YT, SL_PT = Q_YW, Q_PW, Q_YT, Q_PT
I_YC, I_PC, I_FC = Q_YC, Q_PC, Q_FC
SL_OMEGA = X_OMEGA

_TRUCK_OF = np.arange(N_WS) // WS_PER_TRUCK  #: truck of each wheelset
_LEAD = np.arange(N_TR) * WS_PER_TRUCK  #: leading wheelset of each truck
_TRAIL = _LEAD + 1  #: trailing wheelset of each truck
_SIGN = np.array([truck_sign(j) for j in range(N_TR)])  #: +1 front truck, -1 rear truck


@dataclass
class VehicleInputs:
    """Inputs held over a communication step (model.md §3.2).

    V : forward speed [m/s]; T_drive : axle drive torque on every wheelset [N.m]
    Fy, Mz, Tspin : resultant lateral force [N], yaw moment [N.m] and spin torque
        [N.m] of the rails on each wheelset (size 4)
    kappa [1/m], dkappa_ds [1/m^2], phi_se [rad], dphi_se_ds [rad/m] : track
        geometry at the 7 stations
    dFy_dvy [N.s/m], dMz_ddpsi [N.m.s/rad], dTspin_domega [N.m.s/rad], dFy_dy [N/m] :
        optional derivatives of the held contact inputs with respect to the wheelset's
        own rates (and lateral displacement); the model uses
        ``F = F_held + dF/dv * (v - v_ref) + dF/dy * (y - y_ref)`` (V-19). Zero
        (default): the contact inputs are simply held.
    vy_ref, dpsi_ref, omega_ref, y_ref : the states at which the held inputs were
        evaluated
    """

    V: float
    T_drive: float = 0.0
    Fy: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    Mz: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    Tspin: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    kappa: np.ndarray = field(default_factory=lambda: np.zeros(N_STATIONS))
    dkappa_ds: np.ndarray = field(default_factory=lambda: np.zeros(N_STATIONS))
    phi_se: np.ndarray = field(default_factory=lambda: np.zeros(N_STATIONS))
    dphi_se_ds: np.ndarray = field(default_factory=lambda: np.zeros(N_STATIONS))
    dFy_dvy: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    dMz_ddpsi: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    dTspin_domega: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    dFy_dy: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    vy_ref: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    y_ref: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    dpsi_ref: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))
    omega_ref: np.ndarray = field(default_factory=lambda: np.zeros(N_WS))


def initial_state(params: VehicleParams, V: float) -> np.ndarray:
    """Centred vehicle on tangent track, wheelsets rolling (Omega = V/r_o) (model.md §3.8)."""
    x = np.zeros(N_STATES)
    x[SL_OMEGA] = V / params.r_o
    return x


def station_positions(params: VehicleParams, s_lead: float) -> np.ndarray:
    """Along-track positions of the 7 stations for the leading wheelset at s_lead (V-1).

    Wheelsets at s1, s1-2b, s1-2l_s, s1-2l_s-2b; trucks at s1-b, s1-b-2l_s;
    carbody at s1-b-l_s [m].
    """
    b, ls = params.b, params.l_s
    return s_lead - np.array([0.0, 2 * b, 2 * ls, 2 * ls + 2 * b, b, b + 2 * ls, b + ls])


# ---------------------------------------------------------------------------------------
# Element rows (model.md §3.3-§3.5; ROW_* of layout). Every suspension element
# has a deflection that is linear in the 15 positions q: delta = D[r] @ q + d0[r] (d0:
# curving offsets, V-2/V-3), and a rate ddelta = D[r] @ qdot + dd0[r]. The element law
# gives the force (moment) magnitude f[r]; by virtual work the generalized forces on q
# are Q = -D^T f (V-14).


@dataclass(frozen=True)
class _Structure:
    """Constant matrices of one parameter set (built once, model.md V-14)."""

    D: np.ndarray  # (18, 15) deflection rows
    DT_neg: np.ndarray  # -D^T (15, 18)
    k_el: np.ndarray  # (18,) linear stiffness of each row's law
    c_el: np.ndarray  # (18,) linear damping of each row's law
    mass: np.ndarray  # (15,) masses / inertias of q
    inv_m: np.ndarray  # (15,) their inverses
    xw: np.ndarray  # (4,) wheelset x in its truck frame
    xT: np.ndarray  # (2,) truck x in the carbody frame
    pv: np.ndarray  # the scalar parameters (layout.PARAMETERS)
    hardening: bool


_STRUCTURES: dict[int, tuple[VehicleParams, _Structure]] = {}


def structure(p: VehicleParams) -> _Structure:
    """Deflection rows, element constants and masses of a parameter set (cached)."""
    hit = _STRUCTURES.get(id(p))
    if hit is not None and hit[0] is p:
        return hit[1]
    b, ls = p.b, p.l_s
    xw = np.array([b if i % WS_PER_TRUCK == 0 else -b for i in range(N_WS)])
    xT = np.array([ls, -ls])
    yw, pw, yT, pT = Q_YW.start, Q_PW.start, Q_YT.start, Q_PT.start
    D = np.zeros((N_ROWS, N_POS))
    for i in range(N_WS):
        j = int(_TRUCK_OF[i])
        # (V-5) delta_py = y_w - y_T - x_w psi_T + Yp
        D[ROW_PY.start + i, [yw + i, yT + j, pT + j]] = [1.0, -1.0, -xw[i]]
        # (V-6) delta_pz = psi_w - psi_T + dtheta_w
        D[ROW_PZ.start + i, [pw + i, pT + j]] = [1.0, -1.0]
    for j in range(N_TR):
        # (V-8) delta_sy = y_c + x_T psi_c + h_cs phi_c - y_T - Yc
        D[ROW_SY.start + j, [Q_YC, Q_PC, Q_FC, yT + j]] = [1.0, xT[j], p.h_cs, -1.0]
        # (V-8) relative roll = phi_c (+ track twist in d0)
        D[ROW_SX.start + j, Q_FC] = 1.0
        # (V-7) relative yaw (its rate drives the damper): psi_T - psi_c (+ dtheta_T)
        D[ROW_FZ.start + j, [pT + j, Q_PC]] = [1.0, -1.0]
        lead, trail = int(_LEAD[j]), int(_TRAIL[j])
        # (V-9) bending Psi_l - Psi_t; (V-10/V-11) minus the linear steering offset gamma
        D[ROW_B2.start + j, [pw + lead, pw + trail]] = [1.0, -1.0]
        if p.forced:
            g_l, g_t, g_T, g_c = steering_offset_gradient(_SIGN[j:j + 1], b, p.G)
            D[ROW_B2.start + j, [yw + lead, yw + trail, yT + j, Q_PC]] -= [
                g_l[0], g_t[0], g_T[0], g_c[0]]
        # (V-9) shear (Y_l - Y_t) - b (Psi_l + Psi_t)
        D[ROW_S2.start + j, [yw + lead, yw + trail, pw + lead, pw + trail]] = [
            1.0, -1.0, -b, -b]
    k_el = np.zeros(N_ROWS)
    c_el = np.zeros(N_ROWS)
    # laws (V-5 ... V-9), linear parts: two springs per primary/secondary element (the
    # friction rows have none: zero; terms.element_magnitudes adds their law)
    k_el[ROW_PY], c_el[ROW_PY] = 2.0 * p.k_py, 2.0 * p.c_py
    k_el[ROW_PZ], c_el[ROW_PZ] = spring_pair_coefficients(p.k_px, p.c_px, p.d_p)
    k_el[ROW_SY], c_el[ROW_SY] = 2.0 * p.k_sy, 2.0 * p.c_sy
    k_el[ROW_SX], c_el[ROW_SX] = spring_pair_coefficients(p.k_sz, p.c_sz, p.d_s)
    k_el[ROW_B2], k_el[ROW_S2] = p.k_b2, p.k_s2
    inertia = {"y_ws": p.m_w, "psi_ws": p.I_wz, "y_T": p.m_T, "psi_T": p.I_Tz, "y_c": p.m_c,
               "psi_c": p.I_cz, "phi_c": p.I_cx}
    mass = np.empty(N_POS)
    for q, _ in COORDINATES:
        mass[STATE[q]] = inertia[q]
    pv = np.array([float(getattr(p, name)) for name in PARAMETERS])
    s = _Structure(D=D, DT_neg=-D.T.copy(), k_el=k_el, c_el=c_el, mass=mass,
                   inv_m=1.0 / mass, xw=xw, xT=xT, pv=pv,
                   hardening=bool(p.px_breakpoints or p.py_breakpoints))
    if len(_STRUCTURES) > 64:
        _STRUCTURES.clear()
    _STRUCTURES[id(p)] = (p, s)
    return s


@dataclass(frozen=True)
class FrameTerms:
    """Everything that depends on the held inputs only (computed once per step)."""

    d0: np.ndarray  # (18,) curving offsets of the deflections (V-2, V-3, V-10)
    dd0: np.ndarray  # (18,) their rates
    frame_acc: np.ndarray  # (15,) inertial accelerations of the track frames (V-13)
    a_y: np.ndarray  # (7,) lateral unbalance at the stations (V-13, model.md 0-1)
    a_z: np.ndarray  # (7,) track-normal acceleration of gravity + centrifugal
    ddphi_T: np.ndarray  # (2,) roll acceleration of the track plane at the trucks
    pend: float  # m_c a_z h_cs: pendulum stiffness of the carbody roll (V-17)
    q_in0: np.ndarray  # (15,) contact inputs as generalized forces, at zero own rates
    j_in: np.ndarray | None  # (15,) their derivative w.r.t. the own rates (V-19)
    j_pos: np.ndarray | None  # (15,) their derivative w.r.t. the own positions (V-19)
    spin0: np.ndarray  # (4,) spin torque + drive torque at zero spin speed (V-18)
    j_spin: np.ndarray | None
    V: float


def frame_terms(u: VehicleInputs, p: VehicleParams) -> FrameTerms:
    """Curving offsets, frame accelerations and contact terms of the held inputs."""
    return with_contact_terms(track_frame_terms(u, p), u)


def track_frame_terms(u: VehicleInputs, p: VehicleParams) -> FrameTerms:
    """The terms of the track geometry inputs only (V-2, V-3, V-8, V-10, V-13;
    :func:`terms.track_terms`).

    The contact fields are left at zero (no contact input); :func:`with_contact_terms`
    fills them. A slave caches this part on the geometry inputs alone.
    """
    st = structure(p)
    d0, dd0, frame_acc, a_y, a_z, ddphi_T, pend = track_terms(
        u.kappa, u.dkappa_ds, u.phi_se, u.dphi_se_ds, u.V, st.xw, st.xT, st.pv)
    return FrameTerms(d0=d0, dd0=dd0, frame_acc=frame_acc, a_y=a_y, a_z=a_z,
                      ddphi_T=ddphi_T, pend=pend, q_in0=np.zeros(N_POS), j_in=None,
                      j_pos=None, spin0=np.zeros(N_WS) + u.T_drive, j_spin=None, V=u.V)


def with_contact_terms(fr: FrameTerms, u: VehicleInputs) -> FrameTerms:
    """``fr`` with the held contact inputs and their rate corrections (V-19)."""
    q_in0, spin0 = contact_terms(
        u.Fy, u.Mz, u.Tspin, u.dFy_dvy, u.dMz_ddpsi, u.dTspin_domega, u.dFy_dy, u.y_ref,
        u.vy_ref, u.dpsi_ref, u.omega_ref, u.T_drive)
    # the derivatives on the 15 coordinates; None where zero throughout (held inputs)
    if u.dFy_dvy.any() or u.dMz_ddpsi.any():
        j_in = np.zeros(N_POS)
        j_in[SL_YW], j_in[SL_PW] = u.dFy_dvy, u.dMz_ddpsi
    else:
        j_in = None
    if u.dFy_dy.any():
        j_pos = np.zeros(N_POS)
        j_pos[SL_YW] = u.dFy_dy
    else:
        j_pos = None
    j_spin = np.asarray(u.dTspin_domega, dtype=float) if u.dTspin_domega.any() else None
    return replace(fr, q_in0=q_in0, j_in=j_in, j_pos=j_pos, spin0=spin0, j_spin=j_spin)


def _element_laws(p: VehicleParams, st: _Structure, d: np.ndarray,
                  dd: np.ndarray) -> np.ndarray:
    """Force (moment) magnitude of every element row (V-4 ... V-9)."""
    f = element_magnitudes(st.k_el, st.c_el, d, dd, p.c_o, p.T_o)
    if st.hardening:  # (V-4) piecewise-linear primary springs
        f[ROW_PY] = -spring_damper_force(p.k_py, p.c_py, d[ROW_PY], dd[ROW_PY],
                                         p.py_breakpoints, p.py_slope_ratios, n=2)
        f[ROW_PZ] = -yaw_spring_pair_moment(p.k_px, p.c_px, p.d_p, d[ROW_PZ], dd[ROW_PZ],
                                            p.px_breakpoints, p.px_slope_ratios)
    return f


def _rates(x: np.ndarray, fr: FrameTerms, p: VehicleParams, st: _Structure
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Deflections, rates and element magnitudes at state x (V-14)."""
    d, dd = element_deflections(st.D, x, fr.d0, fr.dd0)
    return d, dd, _element_laws(p, st, d, dd)


def derivatives_prepared(x: np.ndarray, fr: FrameTerms, p: VehicleParams) -> np.ndarray:
    """:func:`derivatives` with the input-only terms precomputed by :func:`frame_terms`."""
    st = structure(p)
    _, _, f = _rates(x, fr, p, st)
    v = x[N_POS:2 * N_POS]
    Q = st.DT_neg @ f + fr.q_in0  # (V-14) generalized forces of the elements and contact
    if fr.j_in is not None:
        Q += fr.j_in * v
    if fr.j_pos is not None:
        Q += fr.j_pos * x[0:N_POS]
    Q[I_FC] += fr.pend * x[I_FC]  # (V-17) pendulum moment of the carbody on its springs
    xdot = np.empty(N_STATES)
    xdot[0:N_POS] = v
    xdot[N_POS:2 * N_POS] = Q * st.inv_m - fr.frame_acc  # (V-15 ... V-17)
    spin = fr.spin0 if fr.j_spin is None else fr.spin0 + fr.j_spin * x[SL_OMEGA]
    xdot[SL_OMEGA] = spin / p.I_wy  # (V-18)
    return xdot


def derivatives(t: float, x: np.ndarray, inputs: VehicleInputs,
                params: VehicleParams) -> np.ndarray:
    """Time derivative of the 34-state vector (model.md V-14 ... V-18).

    Parameters
    ----------
    t : time [s] (the equations are autonomous with the inputs held)
    x : state vector (see module docstring)
    inputs : held inputs
    params : vehicle parameter set

    Returns
    -------
    xdot : array of 34 derivatives
    """
    return derivatives_prepared(x, frame_terms(inputs, params), params)


def element_forces(x: np.ndarray, inputs: VehicleInputs,
                   params: VehicleParams) -> dict[str, np.ndarray]:
    """Suspension forces, moments and wheel loads for output; see
    :func:`element_forces_prepared` for the keys."""
    return element_forces_prepared(x, frame_terms(inputs, params), params)


#: keys of :func:`element_forces_prepared` that differ from the output names
_OUTPUT_KEY = {"gamma_b": "gamma", "w_rel_T": "w_rel"}


def output_array(x: np.ndarray, fr: FrameTerms, params: VehicleParams) -> np.ndarray:
    """The element-force and wheel-load outputs at ``x`` in the layout
    ``layout.OUTPUT_ROWS`` (:func:`terms.element_outputs`)."""
    st = structure(params)
    d, dd, f = _rates(x, fr, params, st)
    out = np.empty(N_OUTPUTS)
    element_outputs(x, d, dd, f, fr.d0, fr.frame_acc, fr.a_y, fr.a_z, fr.ddphi_T,
                    st.DT_neg, st.inv_m, st.pv, out)
    return out


def element_forces_prepared(x: np.ndarray, fr: FrameTerms,
                            params: VehicleParams) -> dict[str, np.ndarray]:
    """Suspension forces, moments, deflections and steering offsets for output (V-5 ... V-12).

    Keys: ``F_py`` primary lateral force on each wheelset [N]; ``M_pz`` primary yaw
    moment on each wheelset [N.m]; ``F_sy`` secondary lateral force on the carbody at
    each truck [N]; ``M_fz`` friction-damper yaw moment on each truck [N.m]; ``M_sx``
    secondary roll moment on the carbody at each truck [N.m]; ``M_b2`` interaxle
    bending moment on the trailing wheelset (the leading one gets minus it) [N.m];
    ``F_s2`` interaxle shear force on the trailing wheelset (leading: minus) [N];
    ``gamma`` steering yaw offset of each truck [rad]; ``w_rel`` truck-carbody relative
    yaw rate [rad/s]; ``d_sy`` secondary lateral deflection [m]; ``e_b`` interaxle
    bending deflection [rad]; ``Q_L``, ``Q_R`` wheel loads [N].
    """
    st = structure(params)
    d = element_deflections(st.D, x, fr.d0, fr.dd0)[0]
    out = output_array(x, fr, params)
    res = {_OUTPUT_KEY.get(name, name): out[sl] for name, sl in OUT.items()}
    res["d_sy"], res["e_b"] = d[ROW_SY], d[ROW_B2]
    return res


def wheel_loads(x: np.ndarray, inputs: VehicleInputs,
                params: VehicleParams) -> tuple[np.ndarray, np.ndarray]:
    """Vertical (track-normal) load of each wheel on its rail, Q_L and Q_R [N] (V-20).

    Quasi-static roll balance of each truck with its two wheelsets about the track
    centreline at rail level (model.md §3.7; :func:`terms.wheel_loads`): the
    rails' lateral forces act at rail level and drop out, so the loads depend on the
    state only (no algebraic loop through the contact FMU).
    """
    f = element_forces(x, inputs, params)
    return f["Q_L"], f["Q_R"]


#: Physical bounds of the states (model.md §3.8): beyond them the integration has diverged.
_BOUND = {"y_ws": 0.3, "psi_ws": 0.2, "y_T": 0.5, "psi_T": 0.2, "y_c": 1.0, "psi_c": 0.2,
          "phi_c": 0.3, "vy_ws": 20.0, "dpsi_ws": 20.0, "vy_T": 20.0, "dpsi_T": 20.0,
          "vy_c": 20.0, "dpsi_c": 5.0, "dphi_c": 5.0, "omega_ws": 1.0e4}
STATE_BOUNDS = np.empty(N_STATES)
for _name, _sl in STATE.items():
    STATE_BOUNDS[_sl] = _BOUND[_name]


class VehicleDivergenceError(RuntimeError):
    """The integration left the physical bounds of the states (names time and state)."""


def check_state(t: float, x: np.ndarray) -> None:
    """Raise :class:`VehicleDivergenceError` if any state is non-finite or out of bounds."""
    if (np.abs(x) <= STATE_BOUNDS).all():  # also False for NaN: one test on the fast path
        return
    bad = ~np.isfinite(x) | (np.abs(x) > STATE_BOUNDS)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise VehicleDivergenceError(
            f"vehicle integration diverged at t = {t:.6f} s: {STATE_NAMES[k]} = {x[k]!r} "
            f"(allowed |value| <= {STATE_BOUNDS[k]:g} SI); reduce the sub-step h_sub or "
            "check the contact inputs"
        )
