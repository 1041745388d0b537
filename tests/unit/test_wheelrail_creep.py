"""Cubic saturation properties and creepage kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.fmus.wheelrail.creep import (
    creepages,
    kalker_cubic,
    kalker_forces,
    kalker_slopes,
    kalker_spin_ratio,
    saturation,
)


def test_saturation_properties():
    h = 1e-7
    assert (saturation(h) - saturation(0.0)) / h == pytest.approx(1.0, abs=1e-6)
    assert saturation(3.0) == 1.0
    np.testing.assert_array_equal(saturation(np.array([3.0, 3.5, 10.0, 1e9])), 1.0)
    # first derivative continuous at beta = 3 (left derivative -> 0 = right derivative)
    left = (saturation(3.0) - saturation(3.0 - 1e-6)) / 1e-6
    assert left == pytest.approx(0.0, abs=1e-6)
    b = np.linspace(0, 3, 301)
    assert np.all(np.diff(saturation(b)) > 0)


def test_kalker_cubic_linear_then_saturated():
    """The run-time law (per-load coefficients, C-20..C-22) against Kalker's linear law
    with the absolute coefficients at the load and the cubic saturation's limits."""
    f11, f22, f23, f33, N, mu = 1e7, 9e6, 2e4, 50.0, 5e4, 0.3
    k11, k22, k23, k33 = f11 / N ** (2 / 3), f22 / N ** (2 / 3), f23 / N, f33 / N ** (4 / 3)

    def forces(xi_x, xi_t, phi):
        rx, rt, scale, n23 = kalker_cubic(*kalker_slopes(k11, k22, k23, xi_x, xi_t, phi), N, mu)
        return rx * N, rt * N, kalker_spin_ratio(k23, k33, xi_t, phi, N, n23, scale) * N

    fx, ft, mn = forces(1e-6, -2e-6, 1e-6)
    beta = np.hypot(f11 * 1e-6, -f22 * 2e-6 - f23 * 1e-6) / (mu * N)
    # small beta: the cubic law is linear to first order, F = F_lin (1 - beta/3 + ...)
    assert beta < 2e-3
    assert fx == pytest.approx(-f11 * 1e-6 * (1 - beta / 3), rel=1e-6)
    assert ft == pytest.approx((f22 * 2e-6 - f23 * 1e-6) * (1 - beta / 3), rel=1e-6)
    assert mn == pytest.approx((-f23 * 2e-6 - f33 * 1e-6) * (1 - beta / 3), rel=1e-6)
    fx, ft, mn = forces(0.01, 0.02, 0.0)
    assert np.hypot(fx, ft) == pytest.approx(mu * N, rel=1e-12)
    # direction kept: resultant opposes the linear force direction
    assert ft / fx == pytest.approx((f22 * 0.02) / (f11 * 0.01), rel=1e-12)


def test_the_two_forms_of_kalker_law_agree():
    """The fixed point's form (per load power, C-20 at fixed creepages) and the rate
    derivatives' form (coefficients at the load) are one law to rounding."""
    rng = np.random.default_rng(5)
    k11, k22, k23 = rng.uniform(1e3, 1e5, (3, 50))
    xi_x, xi_t, phi = rng.normal(0.0, 1e-3, (3, 50))
    n = rng.uniform(1e2, 1e5, 50)
    n23 = n ** (2 / 3)
    sx, st, sp = kalker_slopes(k11, k22, k23, xi_x, xi_t, phi)
    fx, ft = kalker_forces(k11 * n23, k22 * n23, k23 * n, xi_x, xi_t, phi)
    np.testing.assert_allclose(sx * n23, fx, rtol=1e-14)
    np.testing.assert_allclose(st * n23 + sp * n, ft, rtol=1e-13, atol=1e-14 * np.abs(ft).max())


def test_creepages_of_a_centred_rolling_wheelset_vanish():
    V, r0, a = 20.0, 0.45, 0.75
    xi_x, xi_t, phi = creepages(V, V / r0, r0, a, 1.0, 0.0, 0.0, 0.0, 0.0)
    assert (xi_x, xi_t, phi) == (0.0, 0.0, 0.0)
    # curve, radial wheelset: inner (left, kappa > 0) wheel lags by -a*kappa
    k = 1 / 200.0
    xi_l = creepages(V, V / r0, r0, a, 1.0, 0.0, 0.0, 0.0, V * k)[0]
    xi_r = creepages(V, V / r0, r0, a, -1.0, 0.0, 0.0, 0.0, V * k)[0]
    assert xi_l == pytest.approx(-a * k) and xi_r == pytest.approx(a * k)
    # coned wheel spin: -Omega sin(delta)/V on the left, + on the right
    d = 0.05
    assert creepages(V, V / r0, r0, a, 1.0, d, 0, 0, 0)[2] == pytest.approx(-np.sin(d) / r0)
    assert creepages(V, V / r0, r0, a, -1.0, d, 0, 0, 0)[2] == pytest.approx(np.sin(d) / r0)
    # yaw angle: lateral creepage -psi/cos(delta)
    assert creepages(V, V / r0, r0, a, 1.0, d, 0, 0.01, 0)[1] == pytest.approx(-0.01 / np.cos(d))


def test_saturation_scale_is_the_cubic_law_over_beta():
    """The branch-free S(beta)/beta (C-22) against the law itself, both sides of 3, and
    its limit 1 for a vanishing creep force."""
    from railcosim.fmus.wheelrail.creep import saturation_scale

    b = np.array([1e-9, 0.1, 1.0, 2.5, 2.999, 3.0, 3.001, 7.0, 1e6])
    np.testing.assert_allclose(saturation_scale(b), saturation(b) / b, rtol=1e-14)
    assert saturation_scale(0.0) == 1.0
