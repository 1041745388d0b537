"""Track layout against the closed-form faired spiral (model.md §1.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcosim.fmus.track.geometry import (
    TrackLayout,
    TrackParameterError,
    balance_speed,
    radius_from_degrees,
)

G = 9.80665
FT, IN = 0.3048, 0.0254


def paper_layout(**kw) -> TrackLayout:
    base = dict(tangent_length=30.0, spiral_length=150 * FT, curve_length=100.0,
                exit_spiral_length=120 * FT, radius=575 * FT, superelevation=6 * IN,
                contact_spacing=4.64 * FT)
    base.update(kw)
    return TrackLayout(**base)


@pytest.mark.parametrize("u, f", [(0.0, 0.0), (0.25, 2 * 0.25**2), (0.5, 0.5),
                                  (0.75, 1 - 2 * 0.25**2), (1.0, 1.0)])
def test_spiral_points_match_the_parabolas(u, f):
    layout = paper_layout()
    s = layout.spiral_start + u * layout.spiral_length
    geo = layout.geometry(np.array([s]))
    k_c = 1 / (575 * FT)
    phi_c = math.asin(6 * IN / (4.64 * FT))
    assert geo["kappa"][0] == pytest.approx(k_c * f, rel=1e-12, abs=1e-15)
    assert geo["phi_se"][0] == pytest.approx(phi_c * f, rel=1e-12, abs=1e-15)
    # slope of the parabolas: 4u/L below the midpoint, 4(1-u)/L above
    slope = (4 * u if u <= 0.5 else 4 * (1 - u)) / layout.spiral_length
    assert geo["dkappa_ds"][0] == pytest.approx(k_c * slope, rel=1e-12, abs=1e-15)


def test_value_and_slope_continuous_at_every_junction():
    layout = paper_layout()
    junctions = [layout.spiral_start, layout.spiral_start + layout.spiral_length / 2,
                 layout.curve_start, layout.curve_end,
                 layout.curve_end + layout.exit_spiral_length / 2, layout.exit_end]
    eps = 1e-6
    for s in junctions:
        left, right = layout.geometry(np.array([s - eps])), layout.geometry(np.array([s + eps]))
        for key in ("kappa", "phi_se"):
            scale = abs(layout.curvature) if key == "kappa" else abs(layout.cant)
            assert abs(left[key][0] - right[key][0]) < 1e-6 * scale
        for key in ("dkappa_ds", "dphi_se_ds"):
            scale = abs(layout.curvature if key == "dkappa_ds" else layout.cant)
            assert abs(left[key][0] - right[key][0]) < 1e-6 * scale


def test_rates_are_derivatives_of_values():
    layout = paper_layout()
    s = np.linspace(-5.0, layout.exit_end + 5.0, 2001)
    h = 1e-4
    geo = layout.geometry(s)
    plus, minus = layout.geometry(s + h), layout.geometry(s - h)
    for value, rate in (("kappa", "dkappa_ds"), ("phi_se", "dphi_se_ds")):
        numeric = (plus[value] - minus[value]) / (2 * h)
        scale = np.max(np.abs(geo[rate]))
        np.testing.assert_allclose(geo[rate], numeric, atol=1e-6 * scale)


def test_left_and_right_curves_are_mirror_images():
    s = np.linspace(0, 200, 501)
    left = paper_layout(hand="left").geometry(s)
    right = paper_layout(hand="right").geometry(s)
    for key in left:
        np.testing.assert_array_equal(right[key], -left[key])
    assert np.all(left["kappa"] >= 0) and np.all(left["phi_se"] >= 0)


def test_tangent_layout_is_straight_and_outside_is_tangent():
    s = np.linspace(-100, 500, 301)
    for arr in TrackLayout(kind="tangent").geometry(s).values():
        assert np.all(arr == 0.0)
    layout = paper_layout()
    geo = layout.geometry(np.array([-50.0, layout.exit_end + 1.0]))
    assert np.all(geo["kappa"] == 0.0) and np.all(geo["dkappa_ds"] == 0.0)


@pytest.mark.parametrize("degrees, paper_ft", [(10.0, 575.0), (5.0, 1150.0), (2.5, 2290.0)])
def test_degrees_of_curvature_give_the_papers_radii(degrees, paper_ft):
    assert radius_from_degrees(degrees) / FT == pytest.approx(paper_ft, rel=5e-3)


def test_balance_speed_of_the_papers_curve_is_45_ft_per_s():
    v = balance_speed(radius_from_degrees(10.0), 6 * IN, 2 * 2.32 * FT)
    assert abs(v / FT - 45.0) < 1.0


@pytest.mark.parametrize("degrees", [5.0, 2.5])
def test_balance_speed_formula(degrees):
    # independent: R from the 100 ft chord, tan of the cant angle from its sine
    r_ft = 50.0 / math.sin(math.radians(degrees / 2))
    sin_phi = 6.0 / (2 * 2.32 * 12.0)
    tan_phi = sin_phi / math.sqrt(1 - sin_phi**2)
    expected = math.sqrt(G / FT * r_ft * tan_phi) * FT
    assert balance_speed(r_ft * FT, 6 * IN, 2 * 2.32 * FT) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("kw, match", [
    (dict(spiral_length=-3.0), "spiral_length = -3.0 m; allowed: > 0"),
    (dict(spiral_length=0.0), "spiral_length = 0.0 m; allowed: > 0"),
    (dict(tangent_length=-1.0), "tangent_length = -1.0 m; allowed: >= 0"),
    (dict(radius=-10.0), "curve_radius = -10.0 m; allowed: > 10 and <= 1e[+]06 m"),
    (dict(radius=0.0), "curve_radius"),
    (dict(superelevation=0.5), r"superelevation = 0.5 m; allowed: <= 0\.3499 m"),
    (dict(superelevation=-0.1), "superelevation = -0.1 m; allowed: >= 0"),
    (dict(hand="up"), "hand = 'up'; allowed: left, right"),
    (dict(kind="zigzag"), "layout = 'zigzag'"),
    (dict(track_length=50.0), "longer than track_length = 50.0 m"),
    (dict(spiral_length=float("nan")), "spiral_length = nan"),
    (dict(radius=20.0, spiral_length=100.0), r"spiral_length = 100.0 m; allowed: <= pi\*R"),
    (dict(radius=20.0, exit_spiral_length=100.0), r"exit_spiral_length = 100.0 m; allowed: "
     r"<= pi\*R = 62.8 m"),
])
def test_bad_layouts_are_rejected_with_the_parameter_named(kw, match):
    with pytest.raises(TrackParameterError, match=match):
        paper_layout(**kw)


def test_bad_degrees_rejected():
    with pytest.raises(TrackParameterError, match="curve_degrees = 0.0"):
        radius_from_degrees(0.0)
