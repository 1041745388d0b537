"""The stability analysis against closed forms (model.md §5.5).

The linearisation (central differences), the eigen-analysis and the critical-speed
search of ``analysis/stability.py`` applied to wheelset 1 of the vehicle model
on its primary springs to a fixed truck, with the linear stand-in contact
(Kalker linear creep, a cone, no gravitational stiffness): Wickens' restrained
wheelset and Klingel's free wheelset are exact closed forms of that system.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcosim.analysis.stability import StabilityError, scan, speed_grid
from railcosim.analysis.stability_checks import (
    RestrainedWheelset,
    klingel_frequency,
    wickens_restrained,
)
from railcosim.analysis.vehicle_standalone import LinearContact
from railcosim.fmus.vehicle.parameter_set import load_design

P0 = load_design("conventional", "new_aar")
K_Y, K_PSI = 1.0e6, 1.0e6  # N/m, N·m/rad: a boundary inside 20-250 mph


def _restrained(k_y: float, k_psi: float):
    return P0.with_values(k_py=k_y / 2.0, k_px=k_psi / (2.0 * P0.d_p ** 2))


@pytest.mark.parametrize("conicity", [0.05, 0.2])
def test_wickens_restrained_wheelset_critical_speed_and_frequency(conicity):
    rw = RestrainedWheelset(_restrained(K_Y, K_PSI),
                            LinearContact(f11=8.0e6, f22=7.0e6, conicity=conicity))
    closed = rw.closed_form()
    found = scan(rw.linearise, np.linspace(2.0, 150.0, 38), "restrained")
    assert found.critical_speed == pytest.approx(closed.critical_speed, rel=1e-3)
    assert found.critical_mode.frequency_Hz == pytest.approx(closed.frequency_Hz, rel=1e-3)
    assert found.critical_mode.shares["wheelset 1"] == pytest.approx(1.0)


def test_wickens_closed_form_is_the_hopf_point_of_its_quartic():
    """Independent of the model: the quartic's root at V_c is i·ω."""
    m, I, f11, f22, a, r0, lam = 1839.0, 742.0, 8.0e6, 7.0e6, 0.707, 0.356, 0.05
    w = wickens_restrained(m, I, K_Y, K_PSI, f11, f22, a, r0, lam)
    V = w.critical_speed
    poly = np.polymul([m, 2 * f22 / V, K_Y], [I, 2 * f11 * a * a / V, K_PSI])
    poly[-1] += 4 * f11 * f22 * a * lam / r0
    roots = np.roots(poly)
    assert np.max(roots.real) == pytest.approx(0.0, abs=1e-6 * w.omega)
    assert np.max(roots.imag[np.abs(roots.real) < 1e-6 * w.omega]) == pytest.approx(w.omega)


@pytest.mark.parametrize("V", [2.0, 5.0])
def test_free_wheelset_runs_at_klingel_frequency(V):
    lam = 0.05
    rw = RestrainedWheelset(_restrained(0.0, 0.0), LinearContact(conicity=lam))
    f = rw.linearise(V).modes[0].frequency_Hz
    assert f == pytest.approx(klingel_frequency(V, lam, P0.r_o, P0.a), rel=1e-3)


def test_result_does_not_depend_on_the_perturbation_size():
    contact = LinearContact(f11=8.0e6, f22=7.0e6, conicity=0.05)
    lam = [RestrainedWheelset(_restrained(K_Y, K_PSI), contact, eps=eps).linearise(60.0)
           .modes[0].eigenvalue for eps in (1e-4, 1e-6, 1e-8)]
    assert max(abs(x - lam[0]) for x in lam) < 1e-6 * abs(lam[0])


def test_stiff_restraint_has_no_boundary():
    with pytest.raises(ValueError, match="stable at every speed"):
        wickens_restrained(1839.0, 742.0, 1e5, 1e7, 8e6, 7e6, 0.707, 0.356, 0.05)


@pytest.mark.parametrize("lo,hi,n,match", [(10.0, 5.0, 10, "empty"), (0.0, 5.0, 10, "> 0"),
                                            (-1.0, 5.0, 10, "> 0"), (1.0, 5.0, 1, "at least 2"),
                                            (math.nan, 5.0, 10, "> 0")])
def test_bad_speed_ranges_are_refused(lo, hi, n, match):
    with pytest.raises(StabilityError, match=match):
        speed_grid(lo, hi, n)
