"""Massless flexible rails: the analytic first-order solution and the rail-velocity solve
(model.md §1.2, T-7, T-8, T-17)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from railcosim.fmus.common.rails import C_RAIL, K_RAIL
from railcosim.fmus.wheelrail.rails import rail_step, solve_rail_velocity

K = 1.459e8  # N/m (1e7 lb/ft)
C = 1.459e5  # N.s/m (1e4 lb s/ft)


def analytic(t: float, force: float, y0: float = 0.0) -> float:
    return force / K + (y0 - force / K) * np.exp(-K * t / C)


def test_step_response_and_static_deflection():
    force = 2.0e4
    y = np.zeros(1)
    t = 0.0
    for _ in range(200):
        y = rail_step(y, np.array([force]), np.array([K]), np.array([C]), 1e-4)
        t += 1e-4
        assert y[0] == pytest.approx(analytic(t, force), rel=1e-12)
    assert y[0] == pytest.approx(force / K, rel=1e-8)  # 20 time constants: steady F/k


@pytest.mark.parametrize("h", [1e-5, 1e-4, 1e-3, 1e-2])
def test_held_force_stepping_is_exact_for_any_step(h):
    force, y0, t_end = -3.0e4, 1.0e-4, 2.0e-2
    n = int(round(t_end / h))
    y = np.array([y0])
    for _ in range(n):
        y = rail_step(y, np.array([force]), np.array([K]), np.array([C]), h)
    assert y[0] == pytest.approx(analytic(n * h, force, y0), rel=1e-10, abs=1e-15)


@pytest.mark.parametrize("row, value, match", [
    (K_RAIL, 0.0, "k_rail = 0.0 N/m; allowed: > 0"), (C_RAIL, 0.0, "c_rail = 0.0 N.s/m; allowed"),
    (K_RAIL, -K, "k_rail"), (K_RAIL, float("inf"), "k_rail = inf")])
def test_bad_rail_parameters(row, value, match):
    # a massless rail needs stiffness and damping > 0 (T-7)
    assert row.accepts(K if row is K_RAIL else C)
    assert match in row.problem(value)


# ---------------------------------------------------------------- the rail-velocity solve
Y = np.array([2.0e-5, -1.0e-5, 0.0, 3.0e-6])  # elastic displacements [m]
KS, CS = np.full(4, K), np.full(4, C)


def linear_creep(a: np.ndarray, d: np.ndarray):
    """F(v) = a - d v: the force of a wheel on its rail with linear creep (d = f22/V > 0)."""
    calls = []

    def force(v):
        calls.append(v.copy())
        return a - d * v
    return force, calls


def test_linear_creep_gives_the_closed_form_in_two_corrections():
    a = np.array([1.5e4, -2.0e3, 5.0e3, 8.0e3])
    d = np.array([7.0e5, 2.0e5, 1.0e6, 0.0])  # the last: a two-point wheel (no v dependence)
    force, calls = linear_creep(a, d)
    sol = solve_rail_velocity(force, Y, KS, CS, np.zeros(4), np.zeros(4), atol=1e-12)
    exact = (a - K * Y) / (C + d)  # c v + k y = a - d v
    np.testing.assert_allclose(sol.v, exact, rtol=1e-12, atol=1e-15)
    assert sol.converged and sol.residual <= 1e-12
    np.testing.assert_allclose(sol.slope[:3], -d[:3], rtol=1e-9)
    # a fixed-point first step, then one exact secant step (linear F), then the check
    assert sol.iterations <= 2 and len(calls) == sol.iterations + 1
    np.testing.assert_array_equal(calls[-1], sol.v)  # the last evaluation is at the solution


def test_known_slope_converges_in_one_correction():
    a, d = np.array([1.5e4, -2.0e3, 3.0e3, 8.0e3]), np.full(4, 7.0e5)
    force, calls = linear_creep(a, d)
    sol = solve_rail_velocity(force, Y, KS, CS, np.zeros(4), -d, atol=1e-12)
    assert sol.iterations == 1 and len(calls) == 2


def test_saturated_creep_matches_a_bracketing_root_finder():
    # a saturating wheel force, monotone decreasing in v (cubic-law-like shape)
    fmax, d = 1.2e4, 9.0e5
    vy = np.array([2.0e-3, -1.0e-2, 5.0e-2, 0.0])

    def f_scalar(v, i):
        return fmax * np.tanh(d * (vy[i] - v) / fmax)

    def force(v):
        return np.array([f_scalar(v[i], i) for i in range(4)])

    sol = solve_rail_velocity(force, Y, KS, CS, np.zeros(4), np.zeros(4), atol=1e-13)
    for i in range(4):
        root = brentq(lambda v, i=i: C * v + K * Y[i] - f_scalar(v, i), -10.0, 10.0,
                      xtol=1e-16, rtol=1e-15)
        assert sol.v[i] == pytest.approx(root, abs=1e-12)
    assert np.all(sol.slope <= 0.0)


def test_the_residual_bound_holds_and_failure_is_reported():
    a, d = np.array([1.5e4, -2.0e3, 3.0e3, 8.0e3]), np.full(4, 7.0e5)
    force, _ = linear_creep(a, d)
    sol = solve_rail_velocity(force, Y, KS, CS, np.zeros(4), np.zeros(4), atol=1e-7)
    exact = (a - K * Y) / (C + d)
    assert np.max(np.abs(sol.v - exact)) <= 1e-7  # |g|/c bounds the velocity error
    bad = solve_rail_velocity(force, Y, KS, CS, np.zeros(4), np.zeros(4), atol=0.0,
                              max_iterations=1)
    assert not bad.converged and bad.iterations == 1
