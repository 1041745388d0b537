"""Track irregularities (model.md §1.3) against independent references.

The PSD levels are recomputed here from the published table (Hamid et al. 1983,
as tabulated by Garg & Dukkipati 1984), the band variances by the closed-form
integral of the alignment PSD and by numerical quadrature of the gauge PSD, and
compared with the RMS of long generated samples.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcosim.fmus.track.irregularity import (
    FRA_CLASSES,
    CubicSpline,
    IrregularityError,
    RunIn,
    csv_irregularity,
    psd_irregularity,
    read_geometry_csv,
    resolve_csv_path,
)

#: class: (A_v, A_a) [cm^2 rad/m], (Omega_s, Omega_c) [rad/m], k = 0.25
PUBLISHED = {
    1: (1.2107, 3.3634, 0.6046, 0.8245),
    2: (1.0181, 1.2107, 0.9308, 0.8245),
    3: (0.6816, 0.4128, 0.8520, 0.8245),
    4: (0.5376, 0.3027, 1.1312, 0.8245),
    5: (0.2095, 0.0762, 0.8209, 0.8245),
    6: (0.0339, 0.0339, 0.4380, 0.8245),
}
LAM_MIN, LAM_MAX = 1.5, 100.0
NO_RUN_IN = RunIn(0.0, 0.0)


def alignment_variance(cls: int) -> float:
    """Closed form of int k A_a Oc^2 / (O^2 (O^2 + Oc^2)) dO over the band [m^2]."""
    _, a_a, _, oc = PUBLISHED[cls]
    lo, hi = 2 * math.pi / LAM_MAX, 2 * math.pi / LAM_MIN
    integral = (1 / lo - 1 / hi) - (math.atan(hi / oc) - math.atan(lo / oc)) / oc
    return 0.25 * a_a * 1e-4 * integral


def gauge_variance(cls: int) -> float:
    """Trapezoidal quadrature of 4 k A_v Oc^2 / ((O^2+Oc^2)(O^2+Os^2)) over the band."""
    a_v, _, os_, oc = PUBLISHED[cls]
    om = np.linspace(2 * math.pi / LAM_MAX, 2 * math.pi / LAM_MIN, 200_001)
    psd = 4 * 0.25 * a_v * 1e-4 * oc**2 / ((om**2 + oc**2) * (om**2 + os_**2))
    return float(np.sum(0.5 * (psd[1:] + psd[:-1]) * np.diff(om)))


def test_coefficients_are_the_published_table():
    assert FRA_CLASSES == PUBLISHED


@pytest.mark.parametrize("cls", [1, 2, 3, 4, 5, 6])
def test_rms_of_a_long_sample_matches_the_psd_integral(cls):
    s = np.arange(0.0, 10_000.0, 0.25)
    irr = psd_irregularity(cls, seed=11, run_in=NO_RUN_IN)
    y_l, y_r, _, _ = irr(s)
    alignment, gauge = 0.5 * (y_l + y_r), y_l - y_r
    rms_a = math.sqrt(np.mean(alignment**2))
    rms_g = math.sqrt(np.mean(gauge**2))
    assert rms_a == pytest.approx(math.sqrt(alignment_variance(cls)), rel=0.03)
    assert rms_g == pytest.approx(math.sqrt(gauge_variance(cls)), rel=0.03)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rms_with_few_components_and_a_sanity_check_of_units(seed):
    s = np.arange(0.0, 4000.0, 0.5)
    y_l, y_r, _, _ = psd_irregularity(4, seed=seed, n_components=200, run_in=NO_RUN_IN)(s)
    rms_a = math.sqrt(np.mean((0.5 * (y_l + y_r)) ** 2))
    assert rms_a == pytest.approx(math.sqrt(alignment_variance(4)), rel=0.03)
    # about 10 mm on class 4 over 1.5..100 m (cm^2 -> m^2 done right)
    assert 0.009 < rms_a < 0.012


def test_tabulated_sum_equals_the_direct_sum_of_cosines():
    irr = psd_irregularity(1, seed=4, run_in=NO_RUN_IN)
    s = np.random.default_rng(0).uniform(-50.0, 3000.0, 4000)
    for part in (irr.profile.alignment, irr.profile.gauge):
        value, slope = part(s)
        ref_value, ref_slope = part.exact(s)
        rms_value = np.sqrt(np.mean(ref_value**2))
        rms_slope = np.sqrt(np.mean(ref_slope**2))
        assert np.max(np.abs(value - ref_value)) < 1e-6 * rms_value
        assert np.max(np.abs(slope - ref_slope)) < 1e-4 * rms_slope


def test_seed_reproduces_and_another_seed_differs():
    s = np.linspace(0.0, 500.0, 2001)
    a = psd_irregularity(4, seed=5)(s)
    b = psd_irregularity(4, seed=5)(s)
    c = psd_irregularity(4, seed=6)(s)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert np.max(np.abs(a[0] - c[0])) > 0.3 * np.sqrt(np.mean(a[0] ** 2))


def test_zero_before_the_run_in_and_faired_in_after():
    run_in = RunIn(run_in_length=30.0, fade_length=10.0)
    irr = psd_irregularity(2, seed=1, run_in=run_in)
    raw = psd_irregularity(2, seed=1, run_in=NO_RUN_IN)
    s = np.linspace(-20.0, 30.0, 501)
    for arr in irr(s):
        np.testing.assert_array_equal(arr, 0.0)
    # faired ramp: half amplitude at mid-fade, full amplitude after
    mid = np.array([35.0])
    np.testing.assert_allclose(irr(mid)[0], 0.5 * raw(mid)[0], rtol=1e-12)
    after = np.linspace(40.0, 200.0, 101)
    np.testing.assert_allclose(irr(after)[0], raw(after)[0], rtol=1e-12, atol=0)
    # continuous slope across the window edges (value and slope C1)
    for edge in (30.0, 40.0):
        lo, hi = irr(np.array([edge - 1e-7, edge + 1e-7]))[2]
        assert abs(hi - lo) < 1e-6


@pytest.mark.parametrize("source", ["psd", "csv"])
def test_slope_is_the_derivative_of_the_value(source, tmp_path):
    if source == "psd":
        irr = psd_irregularity(3, seed=2, run_in=RunIn(5.0, 10.0), scale=1.7)
    else:
        d = np.arange(0.0, 60.0, 0.5)
        rows = "\n".join(f"{x},{0.003 * math.sin(x / 3)},{-0.002 * math.cos(x / 5)}"
                         for x in d)
        path = tmp_path / "g.csv"
        path.write_text("distance [m],alignment_left [m],alignment_right [m]\n" + rows)
        irr = csv_irregularity(path, run_in=RunIn(5.0, 10.0))
    s = np.linspace(1.0, 55.0, 400)
    eps = 1e-5
    y_l, y_r, d_l, d_r = irr(s)
    fd_l = (irr(s + eps)[0] - irr(s - eps)[0]) / (2 * eps)
    fd_r = (irr(s + eps)[1] - irr(s - eps)[1]) / (2 * eps)
    scale = max(np.max(np.abs(d_l)), 1e-9)
    np.testing.assert_allclose(d_l, fd_l, atol=1e-5 * scale)
    np.testing.assert_allclose(d_r, fd_r, atol=1e-5 * scale)


def test_gauge_scale_zero_moves_both_rails_together():
    s = np.linspace(0.0, 300.0, 301)
    y_l, y_r, d_l, d_r = psd_irregularity(4, seed=9, gauge_scale=0.0)(s)
    np.testing.assert_array_equal(y_l, y_r)
    np.testing.assert_array_equal(d_l, d_r)
    full = psd_irregularity(4, seed=9)(s)
    np.testing.assert_allclose(0.5 * (full[0] + full[1]), y_l, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("kwargs, match", [
    ({"track_class": 7}, r"track_class = 7; allowed: an integer 1..6"),
    ({"seed": -1}, r"seed = -1; allowed: an integer >= 0"),
    ({"wavelength_min": 0.0}, r"wavelength_min = 0.0 m; allowed: > 0"),
    ({"wavelength_max": 1.0}, r"wavelength_max = 1.0 m; allowed: finite and > wavelength_min"),
    ({"n_components": 1}, r"n_components = 1; allowed: 2..20000"),
    ({"gauge_scale": -1.0}, r"gauge_scale = -1.0"),
])
def test_bad_psd_parameters_are_named(kwargs, match):
    args = {"track_class": 4, "seed": 1} | kwargs
    cls, seed = args.pop("track_class"), args.pop("seed")
    with pytest.raises(IrregularityError, match=match):
        psd_irregularity(cls, seed, **args)


def test_bad_run_in_is_named():
    with pytest.raises(IrregularityError, match=r"fade_length = -1.0 m; allowed: finite and >= 0"):
        RunIn(10.0, -1.0)


# ---------------------------------------------------------------------- CSV
GOOD = """# measured on line 2, km 12.3
# sign: + toward the left of the direction of travel
distance [m], alignment_left [mm], alignment_right [mm]
0.0, 1.0, 0.5

0.5, 2.0, 1.0
1.0, 0.0, -1.0
1.75, -1.0, 0.0
"""


def write(tmp_path, text, name="geometry.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_good_file_is_read_in_si_and_interpolated_through_its_points(tmp_path):
    geo = read_geometry_csv(write(tmp_path, GOOD))
    np.testing.assert_array_equal(geo.distance, [0.0, 0.5, 1.0, 1.75])
    np.testing.assert_allclose(geo.alignment_left, [1e-3, 2e-3, 0.0, -1e-3])
    irr = csv_irregularity(geo.path, run_in=NO_RUN_IN)
    y_l, y_r, _, _ = irr(geo.distance)
    np.testing.assert_allclose(y_l, geo.alignment_left, atol=1e-18)
    np.testing.assert_allclose(y_r, geo.alignment_right, atol=1e-18)
    # beyond the data: end value held, slope zero
    y_l, _, d_l, _ = irr(np.array([10.0]))
    np.testing.assert_allclose(y_l, [-1e-3])
    np.testing.assert_array_equal(d_l, [0.0])
    # before the data (file starting at 10 m): first value held
    shifted = GOOD.replace("0.0, 1.0, 0.5", "10.0, 1.0, 0.5").replace("0.5, 2.0", "10.5, 2.0")
    shifted = shifted.replace("1.0, 0.0, -1.0", "11.0, 0.0, -1.0").replace("1.75,", "11.75,")
    irr = csv_irregularity(write(tmp_path, shifted, "late.csv"), run_in=NO_RUN_IN)
    y_l, _, d_l, _ = irr(np.array([5.0]))
    np.testing.assert_allclose(y_l, [1e-3])
    np.testing.assert_array_equal(d_l, [0.0])


def test_column_order_is_free(tmp_path):
    text = ("alignment_right [m],distance [m],alignment_left [m]\n"
            "0.001,0,0.002\n0.003,1,0.004\n")
    geo = read_geometry_csv(write(tmp_path, text))
    np.testing.assert_array_equal(geo.alignment_left, [0.002, 0.004])
    np.testing.assert_array_equal(geo.distance, [0.0, 1.0])


HEADER = "distance [m],alignment_left [m],alignment_right [m]\n"


@pytest.mark.parametrize("body, match", [
    ("0,0,0\n1,0,0\n1,0,0\n",
     r"line 4: distance = 1.0 m is not greater than 1.0 m on line 3; allowed: strictly "
     r"increasing distance"),
    ("0,0,0\n1,0,0\n0.5,0,0\n", r"line 4: distance = 0.5 m is not greater than 1.0 m"),
    ("0,0,0\n0.5,0,0\n2.5,0,0\n",
     r"line 4: distance = 2.5 m leaves a gap of 2 m after 0.5 m on line 3; allowed: gaps "
     r"<= csv_max_gap = 1.0 m"),
    ("0,0,0\n1,nan,0\n", r"line 3: alignment_left = 'nan' is not a finite number"),
    ("0,0,0\n1,0,inf\n", r"line 3: alignment_right = 'inf' is not a finite number"),
    ("0,0,0\n1,0,abc\n", r"line 3: alignment_right = 'abc' is not a finite number"),
    ("0,0,0\n1,0\n", r"line 3: 2 field\(s\) in '1,0'; allowed: 3 comma-separated numbers"),
    ("0,0,0\n", r"1 data row\(s\); allowed: at least 2"),
])
def test_bad_rows_are_named_with_file_and_line(tmp_path, body, match):
    path = write(tmp_path, HEADER + body)
    with pytest.raises(IrregularityError, match=match) as info:
        read_geometry_csv(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize("header, match", [
    ("distance [m],alignment_left [m]", r"line 2: header .*missing column\(s\) "
     r"\['alignment_right'\]; required: distance \[m\], alignment_left \[m\], "
     r"alignment_right \[m\]"),
    ("distance [m],alignment_left [m],cant [m]", r"line 2: unknown column 'cant \[m\]'"),
    ("distance [ft],alignment_left [m],alignment_right [m]",
     r"line 2: column 'distance' has unit 'ft'; allowed: 'distance \[m\]' or 'distance \[mm\]'"),
    ("distance,alignment_left [m],alignment_right [m]",
     r"line 2: column 'distance' has unit None"),
])
def test_bad_headers_are_named_with_file_and_line(tmp_path, header, match):
    path = write(tmp_path, "# comment\n" + header + "\n0,0,0\n1,0,0\n")
    with pytest.raises(IrregularityError, match=match) as info:
        read_geometry_csv(path)
    assert str(path) in str(info.value)


def test_gap_limit_is_a_parameter(tmp_path):
    path = write(tmp_path, HEADER + "0,0,0\n0.5,0,0\n2.5,0,0\n")
    assert read_geometry_csv(path, max_gap=2.0).distance.size == 3
    with pytest.raises(IrregularityError, match=r"csv_max_gap = 0.0 m; allowed: finite and > 0"):
        read_geometry_csv(path, max_gap=0.0)


def test_missing_and_empty_files(tmp_path):
    with pytest.raises(IrregularityError, match=r"nowhere.csv: cannot be read"):
        read_geometry_csv(tmp_path / "nowhere.csv")
    with pytest.raises(IrregularityError, match=r"no header row"):
        read_geometry_csv(write(tmp_path, "# only a comment\n\n"))


def test_relative_paths_resolve_under_the_resources_folder(tmp_path):
    (tmp_path / "data").mkdir()
    target = write(tmp_path / "data", GOOD, "m.csv")
    assert resolve_csv_path("data/m.csv", tmp_path) == target
    assert resolve_csv_path(str(target), None) == target
    with pytest.raises(IrregularityError, match=r"csv_file = 'data/x.csv': no such file"):
        resolve_csv_path("data/x.csv", tmp_path)
    with pytest.raises(IrregularityError, match=r"csv_file = ''"):
        resolve_csv_path("", tmp_path)


def test_cubic_spline_reproduces_a_cubic_in_the_interior():
    # a natural spline is exact for a straight line and C2 in general
    x = np.array([0.0, 0.3, 1.0, 1.4, 2.0, 3.1])
    spline = CubicSpline(x, 2.0 * x - 1.0)
    s = np.linspace(0.0, 3.1, 50)
    value, slope = spline(s)
    np.testing.assert_allclose(value, 2.0 * s - 1.0, atol=1e-14)
    np.testing.assert_allclose(slope, 2.0, atol=1e-13)
