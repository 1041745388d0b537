"""The per-step affine form (model.md V-24) against the element-row derivatives (V-14).

Independent path: :func:`eom.derivatives_prepared` rebuilds every element
force from the deflection rows; the affine form multiplies a matrix assembled once.
They must agree to rounding at random states, with contact derivatives, in a spiral
(curvature and cant changing) and with the friction damper both inside its viscous
band and saturated.
"""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.fmus.vehicle.affine import affine_step
from railcosim.fmus.vehicle.eom import (
    N_STATES,
    VehicleInputs,
    derivatives_prepared,
    frame_terms,
    initial_state,
    structure,
)
from railcosim.fmus.vehicle.parameter_set import TRUCK_DESIGNS, load_design

V = 45 * 0.3048
CASES = [(d, p) for d in TRUCK_DESIGNS for p in ("new_aar", "heumann")]


def _inputs(rng: np.random.Generator, derivs: bool) -> VehicleInputs:
    k = 1 / 175.26 * rng.uniform(0.3, 1.0, 7)
    u = VehicleInputs(V=V, T_drive=50.0, Fy=rng.normal(0, 1e4, 4), Mz=rng.normal(0, 1e3, 4),
                      Tspin=rng.normal(0, 5e2, 4), kappa=k, dkappa_ds=rng.normal(0, 1e-4, 7),
                      phi_se=rng.uniform(0, 0.1, 7), dphi_se_ds=rng.normal(0, 1e-3, 7),
                      vy_ref=rng.normal(0, 0.01, 4), dpsi_ref=rng.normal(0, 0.01, 4),
                      omega_ref=np.full(4, V / 0.3556), y_ref=rng.normal(0, 0.005, 4))
    if derivs:
        u.dFy_dvy = -rng.uniform(1e5, 1e6, 4)
        u.dMz_ddpsi = -rng.uniform(1e4, 1e5, 4)
        u.dTspin_domega = -rng.uniform(1e3, 1e4, 4)
        u.dFy_dy = -rng.uniform(1e6, 1e7, 4)
    return u


@pytest.mark.parametrize("design, profile", CASES)
@pytest.mark.parametrize("derivs", [False, True])
def test_affine_form_equals_the_element_rows(design, profile, derivs):
    p = load_design(design, profile)
    assert not structure(p).hardening
    rng = np.random.default_rng(7)
    band = p.T_o / p.c_o  # relative yaw rate at the edge of the viscous band
    for trial in range(20):
        fr = frame_terms(_inputs(rng, derivs), p)
        aff = affine_step(fr, p)
        x = initial_state(p, V) + rng.normal(0, 1e-3, N_STATES)
        # truck 1 inside the band, truck 2 saturated (and the other way round)
        w_target = np.array([0.3, 4.0]) * band * (1 if trial % 2 else -1)
        w_now = aff.W @ x + aff.w0
        x[25:27] += w_target - w_now
        ref = derivatives_prepared(x, fr, p)
        got = aff.derivative(x)
        scale = np.maximum(np.abs(ref), 1e-6)
        assert np.max(np.abs(got - ref) / scale) < 1e-9, (trial, np.argmax(np.abs(got - ref)))


def _state_in_regimes(p, aff, rng, regimes, inside=0.0):
    """A state near the initial one with each truck's damper in its regime of
    ``regimes``: 0 at ``inside`` times the band's edge rate, +1 / -1 at 50 times it."""
    x = initial_state(p, V) + rng.normal(0, 1e-8, N_STATES)
    target = np.array([inside if r == 0 else 50.0 * r for r in regimes]) * p.T_o / p.c_o
    x[25:27] += target - (aff.W @ x + aff.w0)
    return x


def _clipped_rk4(aff, y, h):
    k1 = aff.derivative(y)
    k2 = aff.derivative(y + 0.5 * h * k1)
    k3 = aff.derivative(y + 0.5 * h * k2)
    k4 = aff.derivative(y + h * k3)
    return y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_frozen_regime_map_is_rk4_of_the_clipped_law(design):
    """(V-25) P x + q equals one clipped RK4 step wherever every stage stays in the
    regime, for all nine regime pairs (band, +T_o, -T_o per truck)."""
    p = load_design(design, "new_aar")
    rng = np.random.default_rng(11)
    h = 1.0e-4
    for r0 in (-1, 0, 1):
        for r1 in (-1, 0, 1):
            u = _inputs(rng, True)
            # gentle forcing (tangent track, small contact forces): the in-band
            # quasi-static yaw rates M/c_o stay well inside the band
            u.kappa, u.dkappa_ds = np.zeros(7), np.zeros(7)
            u.phi_se, u.dphi_se_ds = np.zeros(7), np.zeros(7)
            u.Fy, u.Mz = 1e-2 * u.Fy, 1e-2 * u.Mz
            fr = frame_terms(u, p)
            aff = affine_step(fr, p)
            x = _state_in_regimes(p, aff, rng, (r0, r1))
            # the premise: every RK4 stage of this step is in the regime
            k1 = aff.derivative(x)
            k2 = aff.derivative(x + 0.5 * h * k1)
            k3 = aff.derivative(x + 0.5 * h * k2)
            for stage in (x, x + 0.5 * h * k1, x + 0.5 * h * k2, x + h * k3):
                assert aff.regime(stage) == (r0, r1)
            P, q = aff.rk4_map((r0, r1), h)
            ref = _clipped_rk4(aff, x, h)
            assert np.max(np.abs(P @ x + q - ref) / np.maximum(np.abs(ref), 1e-6)) < 1e-10


def test_sub_steps_across_the_band_edge_match_clipped_rk4():
    """The integrator (frozen-regime maps, clipped stages where the regime changes)
    against clipped RK4 at every sub-step, through a yaw transient that crosses the
    band edges of both trucks many times: the same trajectory to 1e-9 of its range."""
    from railcosim.fmus.vehicle.integrator import rk4_advance_prepared

    p = load_design("conventional", "new_aar")
    rng = np.random.default_rng(5)
    fr = frame_terms(_inputs(rng, True), p)
    aff = affine_step(fr, p)
    x0 = initial_state(p, V)
    x0[25:27] = [4.0 * p.T_o / p.c_o, -3.0 * p.T_o / p.c_o]  # both trucks saturated
    x0[10:12] = [2e-3, -1e-3]
    a, b = x0.copy(), x0.copy()
    crossings, seen = 0, aff.regime(a)
    h, n_sub = 5e-4, 5
    traj_a, traj_b = [], []
    for k in range(400):
        a = rk4_advance_prepared(a, k * h, h, h / n_sub, fr, p)
        for _ in range(n_sub):
            b = _clipped_rk4(aff, b, h / n_sub)
        r = aff.regime(a)
        crossings += r != seen
        seen = r
        traj_a.append(a)
        traj_b.append(b)
    A, B = np.array(traj_a), np.array(traj_b)
    span = np.maximum(np.ptp(B, axis=0), 1e-12)
    assert crossings >= 2  # the transient does cross the band edges
    assert np.max(np.abs(A - B) / span) < 1e-9
