"""Profiles: SIMPACK/xy readers, bad files, constructors built from lines and arcs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcosim.fmus.common.units import IN
from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import (
    heumann_wheel,
    new_aar_wheel,
    worn_rail,
)
from railcosim.fmus.wheelrail.preprocessing.profile_files import (
    load_profile,
    read_simpack,
    read_xy,
    write_xy,
)
from railcosim.fmus.wheelrail.preprocessing.profiles import ProfileError, flange_thickness_at

PRW = """header.begin
  version = 1
  type = 1   ! wheel
header.end
spline.begin
  mirror.y = {mirror}
  inversion = 0
  units.len.f = 1000.0
  point.begin
{points}
  point.end
spline.end
"""


def _prw(tmp_path, points, mirror=1):
    p = tmp_path / "w.prw"
    p.write_text(PRW.format(mirror=mirror, points=points))
    return p


def test_simpack_reference_profiles(shared_dir):
    w = read_simpack(shared_dir / "data/profiles/MBench_S1002_v3.prw")
    r = read_simpack(shared_dir / "data/profiles/MBench_UIC60_v3.prr")
    assert w.kind == "wheel" and r.kind == "rail"
    # S1002: flange height 28 mm above the taping line (radius increment), flange at y < 0
    k = int(np.argmax(w.z))
    assert w.z[k] == pytest.approx(0.028, abs=2e-4) and w.y[k] < -0.04
    assert w.z_at(0.0) == pytest.approx(0.0, abs=1e-5)
    # UIC60: head top at z = 0; the kept head (faces up to 85 deg) is 72 mm wide and
    # reaches below the 14 mm gauge depth on the gauge side (y < 0)
    assert np.max(r.z) == pytest.approx(0.0, abs=1e-5)
    assert r.y_max - r.y_min == pytest.approx(0.072, abs=0.002)
    assert r.z[0] < -0.014


def test_simpack_bad_point_names_file_and_line(tmp_path):
    p = _prw(tmp_path, "  10.0 1.0\n  5.0 0.5\n  x y\n")
    with pytest.raises(ProfileError, match=r"w\.prw, line 12: cannot parse point 'x y'"):
        read_simpack(p)


def test_simpack_non_monotone_names_line(tmp_path):
    pts = "\n".join(f"  {y} {0.001 * y * y}" for y in (40, 30, 20, 25, 10, 0, -10))
    p = _prw(tmp_path, pts)
    with pytest.raises(ProfileError, match=r"line 13: lateral coordinate not monotone"):
        read_simpack(p)


def test_simpack_mirror_is_honoured(tmp_path):
    # a flange-like bump at +y in the file: mirror.y=1 puts it at y < 0 (accepted),
    # mirror.y=0 leaves it on the field side (rejected, naming the file)
    pts = "\n".join(f"  {y} {30.0 * math.exp(-((y - 40) / 5) ** 2)}"
                    for y in np.linspace(60, -40, 101))
    w = read_simpack(_prw(tmp_path, pts, mirror=1))
    assert w.y[np.argmax(w.z)] == pytest.approx(-0.040, abs=1e-3)
    with pytest.raises(ProfileError, match="field side"):
        read_simpack(_prw(tmp_path, pts, mirror=0))


def test_xy_round_trip(tmp_path):
    rail = worn_rail()
    write_xy(rail, tmp_path / "rail.txt")
    back = read_xy(tmp_path / "rail.txt", "rail")
    np.testing.assert_allclose(back.y, rail.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.z, rail.z, rtol=0, atol=1e-12)
    with pytest.raises(ProfileError, match="line 3: expected two numbers"):
        (tmp_path / "bad.txt").write_text("0 0\n1 1\nfoo\n")
        read_xy(tmp_path / "bad.txt", "rail")


def test_new_aar_construction():
    w = new_aar_wheel()
    # tread: exactly the 1/20 cone through the tape line
    yy = np.linspace(-0.02, 0.07, 50)
    np.testing.assert_allclose(w.z_at(yy), -yy / 20.0, atol=2e-7)
    # flange height 1 in, flank at 75 deg, thickness as specified at 3/8 in
    assert w.z.max() == pytest.approx(1.0 * IN, abs=1e-6)
    slopes = np.degrees(np.arctan(np.abs(np.diff(w.z) / np.diff(w.y))))
    assert slopes.max() >= 74.9
    assert flange_thickness_at(w, 0.375 * IN) == pytest.approx(w.params["flange_thickness"],
                                                               abs=1e-6)


def test_heumann_and_rail_construction():
    h = heumann_wheel()
    assert h.z_at(0.0) == pytest.approx(0.0, abs=1e-9)
    assert h.slope(0.0) == pytest.approx(-1 / 20, abs=1e-4)
    # concave tread arc of the documented radius
    assert -1.0 / h.convexity(-0.005) == pytest.approx(h.params["tread_radius"], rel=0.02)
    r = worn_rail(inclination=0.0)
    assert 1.0 / r.convexity(0.0) == pytest.approx(10 * IN, rel=0.01)
    rc = worn_rail()  # 1:40 cant: the top surface slope at the old crown top is 1/40
    assert rc.slope(0.0) == pytest.approx(1 / 40, abs=1e-4)


def test_bad_constructor_parameters_name_them():
    with pytest.raises(ProfileError, match="taper = -0.05"):
        new_aar_wheel(taper=-0.05)
    with pytest.raises(ProfileError, match="inclination"):
        worn_rail(inclination=0.5)
    with pytest.raises(ProfileError, match="no such file and not a built-in"):
        load_profile("nonexistent_wheel", "wheel")
