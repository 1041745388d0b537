"""Suspension element laws against hand-computed forces (model.md V-4 ... V-7)."""

from __future__ import annotations

import numpy as np
import pytest
from vehicle_energy import hardening_energy

from railcosim.fmus.vehicle.suspension import (
    friction_damper_moment,
    hardening_shape,
    spring_damper_force,
    yaw_spring_pair_moment,
)


def test_linear_spring_damper_pair():
    # two springs of 1e6 N/m and dampers of 2e3 N.s/m, deflected 3 mm at 0.1 m/s
    f = spring_damper_force(1.0e6, 2.0e3, 0.003, 0.1, n=2)
    assert f == pytest.approx(-2 * (3000.0 + 200.0))


def test_hardening_breakpoints_by_hand():
    k, bps, ratios = 1000.0, (0.01, 0.02), (2.0, 5.0)
    # below the first breakpoint: linear
    assert spring_damper_force(k, 0.0, 0.004, 0.0, bps, ratios) == pytest.approx(-4.0)
    # between: 10 N at the first breakpoint, then slope 2000 N/m
    assert spring_damper_force(k, 0.0, 0.015, 0.0, bps, ratios) == pytest.approx(-20.0)
    # beyond the second: 10 + 20 + 5000*0.005
    assert spring_damper_force(k, 0.0, 0.025, 0.0, bps, ratios) == pytest.approx(-55.0)
    # odd in the deflection
    assert spring_damper_force(k, 0.0, -0.025, 0.0, bps, ratios) == pytest.approx(55.0)
    # the energy is the integral of the force law
    d = np.linspace(-0.03, 0.03, 601)
    h = 1e-7
    de = (hardening_energy(d + h, bps, ratios) - hardening_energy(d - h, bps, ratios)) / (2 * h)
    np.testing.assert_allclose(de, hardening_shape(d, bps, ratios), atol=1e-6)


def test_yaw_pair_moment_by_hand():
    # springs 2e5 N/m at +/-0.6 m, dampers 1e3 N.s/m: relative yaw 0.01 rad at 0.2 rad/s
    m = yaw_spring_pair_moment(2.0e5, 1.0e3, 0.6, 0.01, 0.2)
    assert m == pytest.approx(-2 * 0.6 * (2.0e5 * 0.006 + 1.0e3 * 0.12))
    # hardening acts on the spring deflection d*dpsi: 0.006 m with breakpoint 0.005, ratio 3
    m = yaw_spring_pair_moment(2.0e5, 0.0, 0.6, 0.01, 0.0, (0.005,), (3.0,))
    assert m == pytest.approx(-2 * 0.6 * 2.0e5 * (0.005 + 3 * 0.001))


def test_friction_damper_saturates_with_a_viscous_band():
    T_o, c_o = 10168.6, 1.3558e7
    band = T_o / c_o
    w = np.array([-1.0, -band, -0.5 * band, 0.0, 0.25 * band, band, 2 * band, 0.3])
    m = friction_damper_moment(T_o, c_o, w)
    expected = np.array([T_o, T_o, 0.5 * T_o, 0.0, -0.25 * T_o, -T_o, -T_o, -T_o])
    np.testing.assert_allclose(m, expected, rtol=1e-12)
    # inside the band it is viscous: slope -c_o
    assert (friction_damper_moment(T_o, c_o, 1e-5) / 1e-5) == pytest.approx(-c_o)
