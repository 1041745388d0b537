"""Contact geometry against closed-form cone/arc geometry, symmetry, the paper's profiles."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from railcosim.fmus.common.units import IN
from railcosim.fmus.wheelrail.geometry_table import ContactTable, TableError, columns
from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import (
    heumann_wheel,
    new_aar_wheel,
    worn_rail,
)
from railcosim.fmus.wheelrail.preprocessing.geometry import (
    PairSetup,
    build_table,
    carrying,
    centred_pair,
    equivalent_conicity,
)
from railcosim.fmus.wheelrail.preprocessing.profile_files import read_simpack, read_xy, write_xy
from railcosim.fmus.wheelrail.preprocessing.profiles import Profile

LAM, R_RAIL, R0 = 0.05, 0.3, 0.45


@pytest.fixture(scope="module")
def cone_table():
    s = np.linspace(-0.06, 0.06, 2401)
    wheel = Profile("cone", "wheel", s, -LAM * s, params={"flange_back_y": -0.07})
    u = np.linspace(-0.03, 0.03, 1201)
    rail = Profile("arc", "rail", u, np.sqrt(R_RAIL ** 2 - u ** 2) - R_RAIL)
    setup = PairSetup(wheel, rail, gauge=1.435, gauge_depth=0.001, back_to_back=1.36, r0=R0)
    return setup, build_table(setup, y_max=0.004, step=2e-4)


def _cone_reference(setup: PairSetup, y: float):
    """Exact cone-on-circle contact: 1-D root in roll of the vertical-consistency condition."""
    yw = setup.wheel_origin
    yr, _ = setup.rail_origin()

    def side(phi, sgn):
        d = math.atan(LAM) + sgn * phi  # contact angle = cone slope rotated by the roll
        u = -R_RAIL * math.sin(d)       # rail point of that slope
        zr = math.sqrt(R_RAIL ** 2 - u ** 2) - R_RAIL
        c, s_ = math.cos(phi), math.sin(phi)
        # lateral coincidence of wheel point (Y = sgn*(yw+s), Z = -(r0 - lam*s)) and rail point
        s = (sgn * (yr + u) - y - sgn * yw * c - R0 * s_) / (sgn * c - LAM * s_)
        zc = zr - (sgn * (yw + s) * s_ - (R0 - LAM * s) * c)
        return zc, d, R0 - LAM * s, u

    phi = brentq(lambda p: side(p, 1)[0] - side(p, -1)[0], -0.02, 0.02, xtol=1e-15)
    return phi, side(phi, 1), side(phi, -1)


@pytest.mark.parametrize("y", [0.0, 0.0012, 0.003, -0.0026])
def test_cone_on_arc_matches_closed_form(cone_table, y):
    setup, table = cone_table
    phi, (_, dl, rl, ul), (_, dr, rr, ur) = _cone_reference(setup, y)
    d = table.data
    k = int(np.argmin(np.abs(table.y - y)))
    assert table.y[k] == pytest.approx(y, abs=1e-12)
    assert d["roll_rad"][k] == pytest.approx(phi, abs=2e-7)
    assert d["left_contact_angle_rad"][k] == pytest.approx(dl, abs=2e-5)
    assert d["right_contact_angle_rad"][k] == pytest.approx(dr, abs=2e-5)
    assert d["left_rolling_radius_m"][k] == pytest.approx(rl, abs=2e-7)
    assert d["right_rolling_radius_m"][k] == pytest.approx(rr, abs=2e-7)
    assert d["left_rail_contact_y_m"][k] == pytest.approx(ul, abs=2e-5)
    assert d["right_rail_contact_y_m"][k] == pytest.approx(ur, abs=2e-5)


@pytest.fixture(scope="module")
def aar():
    return build_table(centred_pair(new_aar_wheel(), worn_rail()), y_max=0.012, step=1e-4)


@pytest.fixture(scope="module")
def heumann():
    return build_table(centred_pair(heumann_wheel(), worn_rail()), y_max=0.016, step=1e-4)


def test_symmetry_swaps_left_and_right(aar):
    d = aar.data
    y = aar.y
    rev = np.argsort(-y)
    np.testing.assert_allclose(y[rev], -y, atol=1e-12)
    np.testing.assert_allclose(d["roll_rad"][rev], -d["roll_rad"], atol=1e-9)
    for f in ("contact_angle_rad", "rolling_radius_m", "rail_contact_y_m",
              "wheel_contact_y_m"):
        np.testing.assert_allclose(d[f"right_{f}"][rev], d[f"left_{f}"], atol=1e-8)


def test_new_aar_conicity_clearance_two_point(aar):
    m = aar.meta
    assert m["centred_rolling_radius_m"] == pytest.approx(14.0 * IN, abs=1e-9)
    assert m["tread_conicity"] == pytest.approx(0.05, rel=0.05)
    yfc = m["onsets"]["left"]["y_m"]
    assert yfc / IN == pytest.approx(0.32, abs=0.01)
    assert m["onsets"]["right"]["y_m"] == pytest.approx(-yfc, abs=1e-9)
    k = int(np.argmin(np.abs(aar.y - yfc)))
    d = aar.data
    assert d["left_n_contacts"][k] == 2
    # tread point on the 1/20 cone, flange point on the 75 deg flank
    assert d["left_contact_angle_rad"][k] == pytest.approx(math.atan(0.05), abs=2e-3)
    assert d["left2_contact_angle_rad"][k] == pytest.approx(math.radians(75), abs=2e-3)
    # below the onset: tread only; just past it: the flange carries
    assert np.all(carrying(aar, "left", "contact_angle_rad")[aar.y < yfc] < 0.1)
    assert carrying(aar, "left", "contact_angle_rad")[k + 1] > 1.2


def test_heumann_single_point_and_conicity(heumann):
    m = heumann.meta
    assert m["onsets"]["left"] is None and m["onsets"]["right"] is None
    assert np.all(heumann.data["left_n_contacts"] == 1)
    assert np.all(heumann.data["right_n_contacts"] == 1)
    # the contact moves continuously from tread to flange: no jump in the wheel position
    s = carrying(heumann, "left", "wheel_contact_y_m")
    assert np.max(np.abs(np.diff(s))) < 3e-3
    assert carrying(heumann, "left", "contact_angle_rad").max() > math.radians(65)
    for a in (0.001, 0.002):
        assert equivalent_conicity(heumann, a) == pytest.approx(0.20, rel=0.10)


def test_csv_round_trip(aar, tmp_path):
    aar.write_csv(tmp_path / "t.csv")
    back = ContactTable.read_csv(tmp_path / "t.csv")
    assert back.meta == aar.meta
    for c in columns():
        np.testing.assert_array_equal(back.data[c], aar.data[c])


def test_csv_is_plain_and_metadata_sits_beside_it(aar, tmp_path):
    pd = pytest.importorskip("pandas")
    aar.write_csv(tmp_path / "t.csv")
    df = pd.read_csv(tmp_path / "t.csv")  # no options: plain header + numbers
    assert list(df.columns) == columns() and len(df) == len(aar.y)
    assert all(str(t) == "float64" for t in df.dtypes)
    meta = json.loads((tmp_path / "t.json").read_text())
    assert meta["flange_back_offset_m"] == pytest.approx(-new_aar_wheel().params["flange_back_y"])
    assert meta["flange_back_source"] == "profile constructor (flange_back_y)"
    (tmp_path / "t.json").unlink()
    with pytest.raises(TableError, match="t.json .* is missing"):
        ContactTable.read_csv(tmp_path / "t.csv")


def test_file_wheel_without_flange_back_is_refused(tmp_path):
    write_xy(new_aar_wheel(), tmp_path / "w.txt")
    wheel = read_xy(tmp_path / "w.txt", "wheel")
    with pytest.raises(ValueError, match="flange-back position is not known.*--flange-back-mm"):
        PairSetup(wheel, worn_rail())
    setup = PairSetup(wheel, worn_rail(), back_offset=0.0721)
    assert setup.placement()["flange_back_source"] == "given"
    assert setup.wheel_origin == pytest.approx(0.5 * 53.375 * IN + 0.0721)


def _s1002_uic60(shared_dir, **kw):
    prof = shared_dir / "data/profiles"
    return PairSetup(read_simpack(prof / "MBench_S1002_v3.prw"),
                     read_simpack(prof / "MBench_UIC60_v3.prr"), gauge=1.435,
                     gauge_depth=0.014, back_to_back=1.360, r0=0.460, **kw)


def test_jumps_are_located_whatever_the_grid_step(shared_dir):
    """S1002/UIC60: the flange minimum coexists with the flange-root one for ~6 um only.

    No 0.1 or 0.5 mm row holds both; the bisection must find the same jumps from
    either grid, to the stated tolerance, and the flange jump is the two-point onset.
    """
    setup = _s1002_uic60(shared_dir, back_offset=0.070)
    fine, coarse = (build_table(setup, y_max=0.010, step=st) for st in (1e-4, 5e-4))
    tol = fine.meta["jump_tol_m"]
    assert tol <= 1e-8
    for side in ("left", "right"):
        a, b = fine.meta["tread_jumps_m"][side], coarse.meta["tread_jumps_m"][side]
        assert len(a) == len(b) == 2
        np.testing.assert_allclose(a, b, atol=2 * tol)
        yo = fine.meta["onsets"][side]["y_m"]
        assert coarse.meta["onsets"][side]["y_m"] == pytest.approx(yo, abs=2 * tol)
        lo, hi = fine.meta["onsets"][side]["window_m"]
        assert lo < yo < hi and hi - lo < 1e-4  # narrower than any grid step used
        k = int(np.argmin(np.abs(fine.y - yo)))
        assert fine.data[f"{side}_n_contacts"][k] == 2
        assert fine.data[f"{side}2_contact_angle_rad"][k] > math.radians(45)
    assert fine.meta["flange_clearance_m"]["left"] == pytest.approx(abs(yo), abs=2 * tol)


def test_s1002_uic60_benchmark_pair_is_sensible(shared_dir):
    setup = _s1002_uic60(shared_dir, back_offset=0.070)
    t = build_table(setup, y_max=0.010, step=2e-4)
    d = t.data
    k0 = int(np.argmin(np.abs(t.y)))
    assert d["left_rolling_radius_m"][k0] == pytest.approx(0.460, abs=0.001)
    lam = equivalent_conicity(t, 0.003)
    assert 0.05 < lam < 0.40
    dmax = carrying(t, "left", "contact_angle_rad").max()
    assert math.radians(60) < dmax < math.radians(72)  # S1002 flange angle is 70 deg


def test_profiles_that_never_touch_are_reported():
    s = np.linspace(-0.06, 0.06, 241)
    wheel = Profile("cone", "wheel", s, -0.05 * s, params={"flange_back_y": -0.07})
    u = np.linspace(-0.03, 0.03, 121)
    rail = Profile("arc", "rail", u, np.sqrt(0.09 - u ** 2) - 0.3)
    # back-to-back so small that the wheels sit outside the rails
    setup = PairSetup(wheel, rail, gauge=1.435, gauge_depth=0.001, back_to_back=1.0, r0=0.45)
    with pytest.raises(ValueError, match="do the profiles touch"):
        build_table(setup, y_max=0.002, step=1e-4)
