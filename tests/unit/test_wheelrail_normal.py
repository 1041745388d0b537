"""Normal forces and two-point logic: hand-computed static cases, fallback, hysteresis, signs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcosim.fmus.wheelrail.contact_procedure import (
    ContactInputError,
    Kinematics,
    evaluate_contact,
)
from railcosim.fmus.wheelrail.geometry_table import RuntimeTable
from railcosim.fmus.wheelrail.normal_problem import ContactParams
from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import new_aar_wheel, worn_rail
from railcosim.fmus.wheelrail.preprocessing.geometry import build_table, centred_pair

Q, K, C, V, R0 = 40e3, 1.46e8, 1.46e5, 13.7, 0.3556
FRICTIONLESS = ContactParams(mu=1e-9)


@pytest.fixture(scope="module")
def aar():
    table = build_table(centred_pair(new_aar_wheel(), worn_rail()), y_max=0.012, step=2e-4)
    return table, RuntimeTable.from_table(table)


def kin(n=1, **kw) -> Kinematics:
    base = dict(V=V, y=0.0, vy=0.0, psi=0.0, dpsi=0.0, omega=V / R0, Q_L=Q, Q_R=Q,
                y_rail_L=0.0, y_rail_R=0.0, v_rail_L=0.0, v_rail_R=0.0, k_rail_L=K,
                k_rail_R=K, c_rail_L=C, c_rail_R=C, kappa=0.0)
    base.update(kw)
    return Kinematics(**{k: np.full(n, float(v)) if np.ndim(v) == 0 else np.asarray(v, float)
                         for k, v in base.items()})


def onset_angles(table):
    """Tread and flange contact angles at the left onset row of the CSV-level table."""
    yfc = table.meta["onsets"]["left"]["y_m"]
    k = int(np.argmin(np.abs(table.y - yfc)))
    return yfc, table.data["left_contact_angle_rad"][k], table.data["left2_contact_angle_rad"][k]


def test_single_point_static_loads(aar):
    table, rt = aar
    res = evaluate_contact(rt, FRICTIONLESS, kin(), np.zeros(1, int))
    k0 = int(np.argmin(np.abs(table.y)))
    d = table.data["left_contact_angle_rad"][k0]
    assert res.modes[0] == 0
    assert res.N["L1"][0] == pytest.approx(Q / math.cos(d), rel=1e-9)
    assert res.N["L2"][0] == 0.0
    assert res.Fy_ws[0] == pytest.approx(0.0, abs=1e-6)
    # the coned tread pushes each rail outward by N sin(delta)
    assert res.F_rail_L[0] == pytest.approx(Q * math.tan(d), abs=1e-3)
    assert res.F_rail_R[0] == pytest.approx(-Q * math.tan(d), abs=1e-3)


def test_two_point_hand_computed(aar):
    table, rt = aar
    yfc, d1, d2 = onset_angles(table)
    y_rail = 2e-4
    res = evaluate_contact(rt, FRICTIONLESS, kin(y=yfc + y_rail, y_rail_L=y_rail),
                           np.zeros(1, int))
    F = K * y_rail  # rail carried by the wheelset: k (y - y_fc)
    # N1 cos d1 + N2 cos d2 = Q ; N1 sin d1 + N2 sin d2 = F
    det = math.cos(d1) * math.sin(d2) - math.cos(d2) * math.sin(d1)
    n1 = (Q * math.sin(d2) - F * math.cos(d2)) / det
    n2 = (F * math.cos(d1) - Q * math.sin(d1)) / det
    assert res.modes[0] == 1
    assert res.N["L1"][0] == pytest.approx(n1, rel=1e-6)
    assert res.N["L2"][0] == pytest.approx(n2, rel=1e-6)
    assert res.F_rail_L[0] == pytest.approx(F, rel=1e-9)
    assert res.Y_L[0] == pytest.approx(F, rel=1e-9)
    assert res.LV_L[0] == pytest.approx(F / Q, rel=1e-9)


def test_two_point_equilibrium_with_friction(aar):
    table, rt = aar
    yfc, d1, d2 = onset_angles(table)
    res = evaluate_contact(rt, ContactParams(), kin(y=yfc + 3e-4, y_rail_L=3e-4, psi=0.01,
                                                    kappa=1 / 175.0), np.zeros(1, int))
    assert res.modes[0] == 1
    n1, n2 = res.N["L1"][0], res.N["L2"][0]
    t1, t2 = res.Ft["L1"][0], res.Ft["L2"][0]
    vert = n1 * math.cos(d1) + t1 * math.sin(d1) + n2 * math.cos(d2) + t2 * math.sin(d2)
    lat = n1 * math.sin(d1) - t1 * math.cos(d1) + n2 * math.sin(d2) - t2 * math.cos(d2)
    assert vert == pytest.approx(Q, rel=1e-9)
    assert lat == pytest.approx(K * 3e-4, rel=1e-9)
    for p in ("L1", "L2"):  # saturated resultant never exceeds mu N
        assert math.hypot(res.Fx[p][0], res.Ft[p][0]) <= 0.3 * res.N[p][0] * (1 + 1e-8)
        assert res.work[p][0] >= 0


def test_negative_flange_force_falls_back_to_single_point(aar):
    table, rt = aar
    yfc, _, _ = onset_angles(table)
    # wheelset moving away from the rail: the constrained-rail force k*dy + c*vy < 0
    res = evaluate_contact(rt, FRICTIONLESS, kin(y=yfc + 2e-4, y_rail_L=2e-4, vy=-1.0,
                                                 v_rail_L=-1.0), np.zeros(1, int))
    assert res.modes[0] == 0
    assert res.N["L2"][0] == 0.0
    assert res.delta_L[0] < 0.1  # back on the tread


def test_mode_changes_exactly_at_the_flange_clearance(aar):
    table, rt = aar
    yfc, _, _ = onset_angles(table)
    y_rail = 2e-4
    below = evaluate_contact(rt, FRICTIONLESS, kin(y=yfc + y_rail - 1e-9, y_rail_L=y_rail),
                             np.zeros(1, int))
    at = evaluate_contact(rt, FRICTIONLESS, kin(y=yfc + y_rail, y_rail_L=y_rail),
                          np.zeros(1, int))
    assert below.modes[0] == 0 and at.modes[0] == 1
    # event functions for the reference solver change sign exactly there
    assert below.entry_margin[0, 0] < 0 <= at.entry_margin[0, 0]
    assert at.two_point_margin[0] > 0 and below.two_point_margin[0] == np.inf
    # hysteresis: once in two-point it stays while both normal forces are positive
    back = kin(y=yfc + y_rail - 1e-5, y_rail_L=y_rail)
    assert evaluate_contact(rt, FRICTIONLESS, back, np.array([1])).modes[0] == 1
    assert evaluate_contact(rt, FRICTIONLESS, back, np.array([0])).modes[0] == 0


def test_mirror_symmetry_of_signs(aar):
    _, rt = aar
    a = kin(y=0.004, vy=0.02, psi=0.004, dpsi=0.01, kappa=1 / 200.0, Q_L=35e3, Q_R=45e3,
            y_rail_L=1e-4, y_rail_R=-2e-5, v_rail_L=0.001, v_rail_R=0.0)
    b = kin(y=-0.004, vy=-0.02, psi=-0.004, dpsi=-0.01, kappa=-1 / 200.0, Q_L=45e3, Q_R=35e3,
            y_rail_L=2e-5, y_rail_R=-1e-4, v_rail_L=0.0, v_rail_R=-0.001)
    ra = evaluate_contact(rt, ContactParams(), a, np.zeros(1, int))
    rb = evaluate_contact(rt, ContactParams(), b, np.zeros(1, int))
    assert rb.Fy_ws[0] == pytest.approx(-ra.Fy_ws[0], rel=1e-6)
    assert rb.Mz_ws[0] == pytest.approx(-ra.Mz_ws[0], rel=1e-6)
    assert rb.Tspin_ws[0] == pytest.approx(ra.Tspin_ws[0], rel=1e-6)
    assert rb.F_rail_R[0] == pytest.approx(-ra.F_rail_L[0], rel=1e-6)
    assert rb.N["R1"][0] == pytest.approx(ra.N["L1"][0], rel=1e-6)


def test_creep_force_signs(aar):
    _, rt = aar
    # yawed nose-left: the wheels resist the sideways slip, the rails push the wheelset left
    r = evaluate_contact(rt, ContactParams(), kin(psi=0.002), np.zeros(1, int))
    assert r.Fy_ws[0] > 0
    # spinning faster than rolling (traction): forward creep force, torque decelerates spin
    r = evaluate_contact(rt, ContactParams(), kin(omega=1.001 * V / R0), np.zeros(1, int))
    assert r.Fx["L1"][0] > 0 and r.Fx["R1"][0] > 0 and r.Tspin_ws[0] < 0
    # curve (kappa > 0), radial wheelset: creep moment opposes the absolute yaw rate
    r = evaluate_contact(rt, ContactParams(), kin(kappa=1 / 175.0), np.zeros(1, int))
    assert r.Mz_ws[0] < 0


def test_out_of_range_is_flagged_not_extrapolated(aar):
    _, rt = aar
    lo, hi = rt.y_range
    r = evaluate_contact(rt, ContactParams(), kin(n=2, y=[hi + 1e-3, 0.0]), np.zeros(2, int))
    assert r.derail.tolist() == [2, 0]
    assert np.all(np.isfinite(r.Fy_ws))


@pytest.mark.parametrize("field, value, match", [
    ("Q_L", -1.0, r"Q_L\[1\] = -1.0 N; allowed > 0"),
    ("V", math.nan, r"V\[1\] = nan; allowed: finite"),
    ("omega", -3.0, r"omega\[1\] = -3.0; allowed >= 0"),
])
def test_bad_inputs_name_variable_and_value(aar, field, value, match):
    _, rt = aar
    with pytest.raises(ContactInputError, match=match):
        evaluate_contact(rt, ContactParams(), kin(**{field: value}), np.zeros(1, int))


def _fd(rt, field, h, base_kw, out):
    plus = evaluate_contact(rt, ContactParams(), kin(**{**base_kw, field: base_kw[field] + h}),
                            np.zeros(1, int))
    minus = evaluate_contact(rt, ContactParams(), kin(**{**base_kw, field: base_kw[field] - h}),
                             np.zeros(1, int))
    return (getattr(plus, out)[0] - getattr(minus, out)[0]) / (2 * h)


def test_rate_derivatives_equal_the_tangent_in_the_linear_regime(aar):
    # tiny creepages: saturation scale ~ 1, so secant = tangent; compare with central
    # differences of the full evaluation (spin-creepage couplings are left out of the
    # estimate: they move it by a few percent at most on the tread)
    _, rt = aar
    base = dict(omega=V / R0 * (1 + 1e-5), vy=1e-5, dpsi=1e-5)
    res = evaluate_contact(rt, ContactParams(), kin(**base), np.zeros(1, int))
    for field, out, deriv in (("omega", "Tspin_ws", "dTspin_domega"),
                              ("dpsi", "Mz_ws", "dMz_ddpsi"), ("vy", "Fy_ws", "dFy_dvy")):
        fd = _fd(rt, field, 1e-6, base, out)
        assert fd < 0
        assert getattr(res, deriv)[0] == pytest.approx(fd, rel=0.05), field


def test_rate_derivatives_never_below_the_tangent_in_saturation(aar):
    # strongly saturated spin creep: the secant estimate bounds the tangent from above
    _, rt = aar
    base = dict(omega=V / R0 * 1.02, vy=0.0, dpsi=0.0)
    res = evaluate_contact(rt, ContactParams(), kin(**base), np.zeros(1, int))
    fd = _fd(rt, "omega", 1e-4, base, "Tspin_ws")
    assert res.dTspin_domega[0] <= fd <= 0.0


def test_two_point_wheel_derivatives_are_the_constrained_rail(aar):
    table, rt = aar
    yfc = table.meta["onsets"]["left"]["y_m"]
    res = evaluate_contact(rt, ContactParams(), kin(y=yfc + 1e-4), np.zeros(1, int))
    assert res.modes[0] == 1
    assert res.dFy_dy[0] == -K
    right_creep = evaluate_contact(rt, ContactParams(), kin(), np.zeros(1, int)).dFy_dvy[0] / 2
    assert res.dFy_dvy[0] == pytest.approx(-C + right_creep, rel=0.2)


def test_two_point_rail_force_acts_on_the_elastic_part_of_an_irregular_rail(aar):
    # (C-29) with an unstrained rail position y_irr the constrained-rail force is
    # k (y - y_fc - y_irr) + c (vy - v_irr): shifted by -k y_irr - c v_irr
    table, rt = aar
    yfc = table.meta["onsets"]["left"]["y_m"]
    base = evaluate_contact(rt, ContactParams(), kin(y=yfc + 1e-4, vy=1e-3), np.zeros(1, int))
    irr = evaluate_contact(rt, ContactParams(),
                           kin(y=yfc + 1e-4, vy=1e-3, y_irr_L=2e-5, v_irr_L=4e-4),
                           np.zeros(1, int))
    assert base.modes[0] == irr.modes[0] == 1
    assert irr.F_rail_L[0] - base.F_rail_L[0] == pytest.approx(-K * 2e-5 - C * 4e-4, rel=1e-9)


def test_runtime_interpolation_is_the_hermite_cubic_of_the_table(aar):
    """evaluate_both (power-form coefficients per interval) against scipy's cubic Hermite
    spline through the same nodes and slopes (C-9), on both sides, clipped at the ends."""
    from scipy.interpolate import CubicHermiteSpline

    from railcosim.fmus.wheelrail.geometry_table import RUN_FIELDS

    _, rt = aar
    rng = np.random.default_rng(3)
    lo, hi = rt.y_range
    e = rng.uniform(lo - 1e-3, hi + 1e-3, size=(2, 64))
    got = rt.evaluate_both(e)
    for j, side in enumerate(("left", "right")):
        for k, field in enumerate(RUN_FIELDS):
            spline = CubicHermiteSpline(rt.y, rt.values[side][:, k], rt.slopes[side][:, k])
            ref = spline(np.clip(e[j], lo, hi))
            scale = max(float(np.max(np.abs(rt.values[side][:, k]))), 1e-30)
            assert np.max(np.abs(got[k, j] - ref)) <= 1e-12 * scale, (side, field)
