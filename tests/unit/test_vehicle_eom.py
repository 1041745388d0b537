"""Vehicle equations of motion against independent references (model.md §3).

Independent references used here: exact plane geometry of a clothoid (curving
offsets), whole-vehicle quasi-static overturning balance (wheel loads), a stiffness
matrix written by hand from the spring layout (mode frequencies), energy
conservation (undamped, tangent track) and Table 1 weights in lb.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg
from scipy.integrate import quad
from vehicle_energy import kinetic_energy, potential_energy

from railcosim.fmus.vehicle.eom import (
    N_STATES,
    STATE_NAMES,
    VehicleDivergenceError,
    VehicleInputs,
    derivatives,
    element_forces,
    initial_state,
    station_positions,
    wheel_loads,
)
from railcosim.fmus.vehicle.integrator import rk4_advance
from railcosim.fmus.vehicle.parameter_set import TRUCK_DESIGNS, load_design
from railcosim.fmus.vehicle.suspension import yaw_spring_pair_moment

G = 9.80665
LBF = 4.4482216152605
V = 45 * 0.3048  # 45 ft/s
R = 575 * 0.3048  # 10 deg curve
DESIGNS = [(d, "new_aar") for d in TRUCK_DESIGNS] + [("forced_steered", "heumann")]
IDX = {name: k for k, name in enumerate(STATE_NAMES)}


def _undamped(p):
    return p.with_values(c_px=0.0, c_py=0.0, c_sy=0.0, c_sz=0.0, c_o=0.0, T_o=0.0)


def _steady(kappa, phi, V=V):
    return VehicleInputs(V=V, kappa=np.full(7, kappa), phi_se=np.full(7, phi))


def _kinematic_state(p, kappa, V=V):
    """Bodies on the chords of a circle: trucks b^2/(2R), carbody also l_s^2/(2R) inward."""
    x = initial_state(p, V)
    # exact mid-ordinates of chords of half-length b and l_s (sagitta R - sqrt(R^2 - l^2))
    r = 1.0 / abs(kappa)
    sag = lambda half: np.sign(kappa) * (r - np.sqrt(r * r - half * half))  # noqa: E731
    x[IDX["y_T[1]"]] = x[IDX["y_T[2]"]] = sag(p.b)
    x[IDX["y_c"]] = sag(p.b) + sag(p.l_s)
    return x


@pytest.mark.parametrize("design, profile", DESIGNS)
def test_tangent_centred_vehicle_stays_centred_exactly(design, profile):
    p = load_design(design, profile)
    u = VehicleInputs(V=V, T_drive=0.0)
    x0 = initial_state(p, V)
    assert np.all(derivatives(0.0, x0, u, p) == 0.0)
    x = x0
    for n in range(200):
        x = rk4_advance(x, n * 5e-3, 5e-3, 1e-4, u, p)
    assert np.all(x[:30] == 0.0)
    assert np.all(x[30:] == V / p.r_o)
    # the drive torque spins the free wheelsets up at T/I_wy, nothing else moves
    T = 420 * LBF * 0.3048
    u = VehicleInputs(V=V, T_drive=T)
    x = x0
    for n in range(10):
        x = rk4_advance(x, n * 1e-2, 1e-2, 1e-4, u, p)
    assert np.all(x[:30] == 0.0)
    np.testing.assert_allclose(x[30:], V / p.r_o + T / p.I_wy * 0.1, rtol=1e-12)


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_static_wheel_loads_are_the_weight_shares(design):
    p = load_design(design, "new_aar")
    w_w = 4054.0 if design == "conventional" else 4854.0
    share = (w_w + 4697.0 / 2 + 70190.0 / 4) / 2 * LBF  # Table 1 weights per wheel
    Q_L, Q_R = wheel_loads(initial_state(p, V), VehicleInputs(V=V), p)
    np.testing.assert_allclose(Q_L, share, rtol=1e-12)
    np.testing.assert_allclose(Q_R, share, rtol=1e-12)


@pytest.mark.parametrize("design, profile", DESIGNS)
@pytest.mark.parametrize("hand", [1.0, -1.0])
def test_steady_curve_kinematic_positions(design, profile, hand):
    """At balance speed the bodies on the kinematic positions are in equilibrium; the
    forced-steering offsets equal the radial relative yaw 2b/R with the curve's sign."""
    p = load_design(design, profile)
    kappa = hand / R
    phi = np.arctan(V * V * kappa / G)  # balance: V^2 kappa cos(phi) = g sin(phi)
    u = _steady(kappa, phi)
    x = _kinematic_state(p, kappa)
    f = element_forces(x, u, p)
    xd = derivatives(0.0, x, u, p)
    scale = p.k_py * p.b**2 / R  # force scale of a mid-ordinate error
    np.testing.assert_allclose(f["F_py"], 0.0, atol=1e-3 * scale)
    np.testing.assert_allclose(f["F_sy"], 0.0, atol=1e-3 * p.k_sy * p.l_s**2 / R)
    # trucks and carbody: no acceleration (primary yaw moments cancel in each truck)
    for name in ("vy_T[1]", "vy_T[2]", "vy_c", "dphi_c"):
        assert abs(xd[IDX[name]]) < 1e-3 * 2 * p.k_sy * p.l_s**2 / R / p.m_T, name
    for name in ("dpsi_T[1]", "dpsi_T[2]", "dpsi_c"):
        assert abs(xd[IDX[name]]) < 1e-3, name
    # wheelsets: lateral equilibrium; yaw moment from the primary yaw springs only
    # (they resist the radial yaw +/- b/R: moment -2 k_px d_p^2 (+/- b kappa))
    np.testing.assert_allclose(xd[15:19], 0.0, atol=1e-3 * G)
    m_expected = -2 * p.k_px * p.d_p**2 * p.b * kappa * np.array([1, -1, 1, -1])
    np.testing.assert_allclose(f["M_pz"], m_expected, rtol=1e-9)
    if design == "forced_steered":
        np.testing.assert_allclose(f["gamma"], 2 * p.b * kappa, rtol=1e-2)
        assert np.all(np.sign(f["gamma"]) == np.sign(kappa))  # leading nose toward centre
        np.testing.assert_allclose(f["M_b2"], 0.0, atol=1e-2 * p.k_b2 * p.b / R)
        np.testing.assert_allclose(f["F_s2"], 0.0, atol=1e-6 * p.k_s2 * p.b**2 / R)
    elif design == "self_steered":
        # the bending spring resists the radial relative yaw: +k_b2*2b/R on the trailing
        np.testing.assert_allclose(f["M_b2"], p.k_b2 * 2 * p.b * kappa, rtol=1e-9)
        np.testing.assert_allclose(f["gamma"], 0.0)
    else:
        np.testing.assert_allclose(f["M_b2"], 0.0)


def test_steering_offset_responds_to_carbody_yaw_with_the_derived_signs():
    p = load_design("forced_steered", "new_aar")
    kappa = 1.0 / R
    u = _steady(kappa, 0.0)
    x = _kinematic_state(p, kappa)
    g0 = element_forces(x, u, p)["gamma"]
    x[IDX["psi_c"]] += 1e-3  # carbody nose to the left: front truck yaws less, rear more
    g1 = element_forces(x, u, p)["gamma"]
    np.testing.assert_allclose(g1 - g0, -2 * p.G * 1e-3 * np.array([1.0, -1.0]), rtol=1e-9)


def _clothoid_state(p, k0, k1, s_c=0.0):
    """Exact plane geometry of a rigid vehicle on the chords of a clothoid.

    Curvature kappa(s) = k0 + k1*s about the carbody station. Wheelsets sit on the
    centreline, radial; each truck on the chord of its wheelsets; the carbody on the
    chord of the truck centres. Returns (x, kappa at stations, wheelset yaw diffs).
    """
    s_lead = s_c + p.b + p.l_s
    st = station_positions(p, s_lead)

    def theta(s):
        return k0 * s + 0.5 * k1 * s * s

    def point(s):
        X = quad(lambda q: np.cos(theta(q)), 0.0, s, epsabs=1e-14, epsrel=1e-14)[0]
        Y = quad(lambda q: np.sin(theta(q)), 0.0, s, epsabs=1e-14, epsrel=1e-14)[0]
        return np.array([X, Y])

    def local(pt, s):  # lateral offset of pt from the centreline point at s
        n = np.array([-np.sin(theta(s)), np.cos(theta(s))])
        return float((pt - point(s)) @ n)

    def geometry(shift):
        s = st + shift
        P = [point(q) for q in s[:4]]
        C = [0.5 * (P[0] + P[1]), 0.5 * (P[2] + P[3])]
        th_T = [np.arctan2(*(P[0] - P[1])[::-1]), np.arctan2(*(P[2] - P[3])[::-1])]
        body = 0.5 * (C[0] + C[1])
        th_c = np.arctan2(*(C[0] - C[1])[::-1])
        q = np.zeros(15)
        q[8:10] = [local(C[0], s[4]), local(C[1], s[5])]
        q[10:12] = [th_T[0] - theta(s[4]), th_T[1] - theta(s[5])]
        q[12] = local(body, s[6])
        q[13] = th_c - theta(s[6])
        return q, np.array(th_T) - th_c

    h = 1e-3
    qp, relp = geometry(h)
    qm, relm = geometry(-h)
    q0, _ = geometry(0.0)
    x = initial_state(p, V)
    x[:15] = q0
    x[15:30] = V * (qp - qm) / (2 * h)
    w_rel = V * (relp - relm) / (2 * h)
    _, rel0 = geometry(0.0)
    return x, k0 + k1 * st, w_rel, rel0


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_curving_offsets_match_exact_clothoid_geometry(design):
    """V-2/V-3: a rigid vehicle following a spiral has no suspension deflection, and the
    truck-carbody relative yaw rate equals the geometric one (+/- l_s V dkappa/ds)."""
    p = _undamped(load_design(design, "new_aar"))
    p = p.with_values(c_py=1e5, c_sy=1e5)  # dampers on, to test the offset rates
    L_sp = 45.72
    k1 = (1.0 / R) / L_sp
    k0 = 0.5 / R
    x, kap, w_rel_geo, rel_geo = _clothoid_state(p, k0, k1)
    u = VehicleInputs(V=V, kappa=kap, dkappa_ds=np.full(7, k1))
    f = element_forces(x, u, p)
    assert np.max(np.abs(f["F_py"])) < 1e-3 * 2 * p.k_py * p.b**2 * k0
    assert np.max(np.abs(f["F_sy"])) < 1e-3 * 2 * p.k_sy * p.l_s**2 * k0
    np.testing.assert_allclose(f["w_rel"], w_rel_geo, rtol=2e-3)
    np.testing.assert_allclose(w_rel_geo, p.l_s * V * k1 * np.array([1, -1]), rtol=1e-2)
    if design == "forced_steered":
        # the linkage commands 2G times the geometric truck-carbody relative yaw (+/-):
        # in a spiral that is b*(kappa_T + kappa_c), not the local radial 2b*kappa_T
        np.testing.assert_allclose(f["gamma"], 2 * p.G * rel_geo * np.array([1, -1]),
                                   rtol=1e-3)


def _equilibrium_with_wheelsets_held(p, u, x0):
    """Solve trucks + carbody static equilibrium, wheelsets held at x0 (zero rates)."""
    free = list(range(8, 15))

    def resid(q):
        x = x0.copy()
        x[free] = q
        return derivatives(0.0, x, u, p)[[k + 15 for k in free]]

    # the equations are linear in these positions: one Newton step with a
    # finite-difference Jacobian is exact (checked by the residual)
    q0 = x0[free]
    r0 = resid(q0)
    J = np.column_stack([(resid(q0 + 1e-6 * e) - resid(q0 - 1e-6 * e)) / 2e-6
                         for e in np.eye(len(free))])
    q = q0 - np.linalg.solve(J, r0)
    assert np.max(np.abs(resid(q))) < 1e-9 * np.max(np.abs(r0))
    x = x0.copy()
    x[free] = q
    return x


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_load_transfer_equals_the_whole_vehicle_overturning_moment(design):
    p = load_design(design, "new_aar")
    kappa, phi = 1.0 / R, 0.02  # cant deficiency: a_y = V^2/R cos(phi) - g sin(phi) > 0
    u = _steady(kappa, phi)
    x = _equilibrium_with_wheelsets_held(p, u, _kinematic_state(p, kappa))
    Q_L, Q_R = wheel_loads(x, u, p)
    a_y = V * V * kappa * np.cos(phi) - G * np.sin(phi)
    a_z = G * np.cos(phi) + V * V * kappa * np.sin(phi)
    # heights above the rail: axle r_o, truck r_o + h_tp, carbody r_o + h_tp + h_ts + h_cs
    z_T, z_c = p.r_o + p.h_tp, p.r_o + p.h_tp + p.h_ts + p.h_cs
    y_T, y_c = x[8:10], x[12]
    M = (p.m_c * (a_y * z_c - a_z * (y_c - p.l_s**2 * kappa / 2))
         + np.sum(p.m_T * (a_y * z_T - a_z * y_T)) + 4 * p.m_w * a_y * p.r_o)
    total = p.m_c + 2 * p.m_T + 4 * p.m_w
    np.testing.assert_allclose(np.sum(Q_L + Q_R), total * a_z, rtol=1e-12)
    np.testing.assert_allclose(p.a * np.sum(Q_L - Q_R), -M, rtol=1e-9)
    assert np.all(Q_R > Q_L)  # the outer (right) wheels are loaded in a left curve


def _hand_stiffness(p):
    """K and M of trucks + carbody with the wheelsets held, written from the spring layout.

    Coordinates q = (y_T1, y_T2, psi_T1, psi_T2, y_c, psi_c, phi_c).
    """
    springs = []  # (stiffness, deflection row)
    for j, s in enumerate((1.0, -1.0)):
        for xw in (p.b, -p.b):  # primary lateral: wheelset (held) minus truck point
            row = np.zeros(7)
            row[j], row[2 + j] = -1.0, -xw
            springs.append((2 * p.k_py, row))
        row = np.zeros(7)  # primary yaw of each of the 2 wheelsets: springs at +/- d_p
        row[2 + j] = -p.d_p
        springs.append((2 * 2 * p.k_px, row))
        row = np.zeros(7)  # secondary lateral at the pivot, 2 per truck
        row[4], row[5], row[6], row[j] = 1.0, s * p.l_s, p.h_cs, -1.0
        springs.append((2 * p.k_sy, row))
        row = np.zeros(7)  # secondary vertical pair: d_s * roll
        row[6] = p.d_s
        springs.append((2 * p.k_sz, row))
        if p.forced:  # k_b2 against the linkage offset gamma = s 2G (-psi_c) + 2(G+1)/b (-y_T)
            row = np.zeros(7)
            row[5], row[j] = 2 * s * p.G, 2 * (p.G + 1) / p.b
            springs.append((p.k_b2, row))
    K = sum(k * np.outer(r, r) for k, r in springs)
    K[6, 6] -= p.m_c * G * p.h_cs  # pendulum effect of the carbody on its springs
    M = np.diag([p.m_T, p.m_T, p.I_Tz, p.I_Tz, p.m_c, p.I_cz, p.I_cx])
    return K, M


def _code_frequencies(p):
    u = VehicleInputs(V=V)
    x0 = initial_state(p, V)
    free = list(range(8, 15))
    J = np.zeros((7, 7))
    h = 1e-6
    for c, k in enumerate(free):
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        J[:, c] = (derivatives(0, xp, u, p) - derivatives(0, xm, u, p))[[f + 15 for f in free]]
    J /= 2 * h
    return np.sort(np.sqrt(np.linalg.eigvals(-J).real))


@pytest.mark.parametrize("design, profile", DESIGNS)
def test_mode_frequencies_match_an_independent_eigenvalue_computation(design, profile):
    p = _undamped(load_design(design, profile))
    K, M = _hand_stiffness(p)
    w2 = linalg.eigh(K, M, eigvals_only=True)
    ref = np.sort(np.sqrt(w2))
    np.testing.assert_allclose(_code_frequencies(p), ref, rtol=1e-2)
    # carbody lateral/roll and yaw in the usual range of a transit car (0.3 .. 3 Hz)
    assert 0.3 < ref[0] / (2 * np.pi) < 3.0


def _energy_run(p, x0, h_sub, t_end=10.0, h=0.05):
    u = VehicleInputs(V=V)
    e0 = kinetic_energy(x0, p) + potential_energy(x0, u, p)
    x, err = x0, 0.0
    for n in range(int(round(t_end / h))):
        x = rk4_advance(x, n * h, h, h_sub, u, p, check=False)  # free rigid drift
        e = kinetic_energy(x, p) + potential_energy(x, u, p)
        err = max(err, abs(e - e0))
    return err / e0


def test_energy_is_conserved_without_dampers_to_fourth_order():
    p = _undamped(load_design("forced_steered", "heumann"))
    rng = np.random.default_rng(4)
    x0 = initial_state(p, V)
    x0[:15] = rng.normal(0, 2e-3, 15)
    x0[15:30] = rng.normal(0, 2e-2, 15)
    e1 = _energy_run(p, x0, 1.0e-3)
    e2 = _energy_run(p, x0, 0.5e-3)
    assert e1 < 1e-4
    # RK4 on an undamped linear oscillator: |R(i w h)|^2 = 1 - (w h)^6/72 + ..., so the
    # energy error over a fixed time scales as h^5 (32x per halving; model.md V-21),
    # while the state error scales as h^4 (next test)
    assert 25.0 < e1 / e2 < 36.0, (e1, e2)


def test_state_error_falls_sixteenfold_when_the_sub_step_halves():
    p = _undamped(load_design("self_steered", "new_aar"))
    rng = np.random.default_rng(7)
    x0 = initial_state(p, V)
    x0[:15] = rng.normal(0, 2e-3, 15)
    x0[15:30] = rng.normal(0, 2e-2, 15)
    u = VehicleInputs(V=V)
    # exact solution of the linear, undamped, unforced system: expm(A t) x0
    A = np.column_stack([(derivatives(0, x0 + 1e-3 * e, u, p)
                          - derivatives(0, x0 - 1e-3 * e, u, p)) / 2e-3
                         for e in np.eye(N_STATES)])
    t_end = 2.0
    exact = linalg.expm(A * t_end) @ x0
    errs = []
    for h_sub in (1.0e-3, 0.5e-3):
        x = x0
        for n in range(40):
            x = rk4_advance(x, n * 0.05, 0.05, h_sub, u, p, check=False)
        errs.append(np.max(np.abs(x[:30] - exact[:30])))
    assert 13.0 < errs[0] / errs[1] < 19.0, errs


def test_diverging_integration_stops_with_time_and_state():
    p = load_design("conventional", "new_aar")
    u = VehicleInputs(V=V, Fy=np.array([5e7, 0, 0, 0]))
    x = initial_state(p, V)
    with pytest.raises(VehicleDivergenceError, match=r"diverged at t = 0\.0\d+ s: v?y_ws\[1\]"):
        for n in range(100):
            x = rk4_advance(x, n * 5e-3, 5e-3, 1e-4, u, p)
    assert N_STATES == 34


def test_primary_hardening_acts_in_the_equations():
    ov = {"py_breakpoints": ([0.01], "m"), "py_slope_ratios": ([3.0], "-"),
          "px_breakpoints": ([0.002], "m"), "px_slope_ratios": ([4.0], "-")}
    p = load_design("conventional", "new_aar", overrides=ov)
    x = initial_state(p, V)
    x[IDX["y_ws[1]"]] = 0.02  # 10 mm linear + 10 mm at 3x
    x[IDX["psi_ws[2]"]] = 0.01  # spring deflection d_p*0.01 = 5.85 mm: 2 mm + 3.85 mm at 4x
    f = element_forces(x, VehicleInputs(V=V), p)
    assert f["F_py"][0] == pytest.approx(-2 * p.k_py * (0.01 + 3 * 0.01), rel=1e-12)
    d = p.d_p * 0.01
    assert f["M_pz"][1] == pytest.approx(-2 * p.d_p * p.k_px * (0.002 + 4 * (d - 0.002)),
                                         rel=1e-12)
    # and the accelerations see them (wheelset 1 lateral: primary force only)
    xd = derivatives(0.0, x, VehicleInputs(V=V), p)
    assert xd[IDX["vy_ws[1]"]] == pytest.approx(f["F_py"][0] / p.m_w, rel=1e-12)


def test_primary_yaw_rows_are_the_yaw_pair_law_by_hand():
    """(V-6) The element rows' primary yaw moment (both paths evaluate these rows) is the
    spring pair's law without breakpoints, and by hand -2 d_p^2 (k_px dpsi + c_px dpsi')
    for the wheelset's yaw relative to its truck on tangent track."""
    p = load_design("self_steered", "new_aar")
    rng = np.random.default_rng(6)
    x = initial_state(p, V) + rng.normal(0, 1e-3, N_STATES)
    M = element_forces(x, VehicleInputs(V=V), p)["M_pz"]
    for i in range(4):
        j = i // 2
        rel = x[IDX[f"psi_ws[{i + 1}]"]] - x[IDX[f"psi_T[{j + 1}]"]]
        rate = x[IDX[f"dpsi_ws[{i + 1}]"]] - x[IDX[f"dpsi_T[{j + 1}]"]]
        assert M[i] == yaw_spring_pair_moment(p.k_px, p.c_px, p.d_p, rel, rate)
        assert M[i] == pytest.approx(-2 * p.d_p**2 * (p.k_px * rel + p.c_px * rate),
                                     rel=1e-12)


def test_rate_corrected_contact_input_equals_the_held_value_at_the_reference_rate():
    p = load_design("self_steered", "heumann")
    x = initial_state(p, V)
    x[15:19] = [0.1, -0.2, 0.05, 0.0]
    held = VehicleInputs(V=V, Fy=np.full(4, 1e3))
    corr = VehicleInputs(V=V, Fy=np.full(4, 1e3), dFy_dvy=np.full(4, -2e6),
                         vy_ref=x[15:19].copy())
    np.testing.assert_allclose(derivatives(0, x, corr, p), derivatives(0, x, held, p),
                               rtol=1e-12, atol=1e-12)
    x2 = x.copy()
    x2[15] += 1e-3
    dv = derivatives(0, x2, corr, p)[15] - derivatives(0, x2, held, p)[15]
    assert dv == pytest.approx(-2e6 * 1e-3 / p.m_w, rel=1e-9)


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_carbody_lean_under_cant_deficiency_by_hand(design):
    """Static equilibrium: the secondaries carry m_c a_y; the carbody leans outward by
    phi = h_cs m_c a_y / (4 k_sz d_s^2 - m_c a_z h_cs) (roll balance about its centre)."""
    p = load_design(design, "heumann")
    kappa, phi_se = 1.0 / R, 0.02
    u = _steady(kappa, phi_se)
    x = _equilibrium_with_wheelsets_held(p, u, _kinematic_state(p, kappa))
    a_y = V * V * kappa * np.cos(phi_se) - G * np.sin(phi_se)
    a_z = G * np.cos(phi_se) + V * V * kappa * np.sin(phi_se)
    f = element_forces(x, u, p)
    np.testing.assert_allclose(np.sum(f["F_sy"]), p.m_c * a_y, rtol=1e-9)
    lean = p.h_cs * p.m_c * a_y / (4 * p.k_sz * p.d_s**2 - p.m_c * a_z * p.h_cs)
    np.testing.assert_allclose(x[IDX["phi_c"]], lean, rtol=1e-9)
    assert lean > 0  # left side up: leaning out of the (left-hand) curve


def test_free_bodies_feel_the_frame_accelerations_of_a_spiral():
    """No suspension at all: each body keeps its absolute heading and straight path, so
    in the track frame psi'' = -V^2 dkappa/ds and y'' = -a_y (spiral forcing, V-13)."""
    p = load_design("conventional", "new_aar").with_values(
        k_px=0.0, c_px=0.0, k_py=0.0, c_py=0.0, k_sy=0.0, c_sy=0.0, k_sz=0.0, c_sz=0.0,
        c_o=0.0, T_o=0.0)
    kap = np.linspace(1e-3, 4e-3, 7)
    dk = np.full(7, 2e-4)
    u = VehicleInputs(V=V, kappa=kap, dkappa_ds=dk)
    xd = derivatives(0.0, initial_state(p, V), u, p)
    np.testing.assert_allclose(xd[[19, 20, 21, 22, 25, 26, 28]], -V * V * 2e-4, rtol=1e-12)
    np.testing.assert_allclose(xd[[15, 16, 17, 18, 23, 24, 27]], -V * V * kap, rtol=1e-12)
