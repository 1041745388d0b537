"""FASTSIM against CONTACT's published FASTSIM example and, linearly, Kalker's coefficients.

Reference: CONTACT's example ``fastsim`` (E.A.H. Vollebregt, open-source CONTACT,
github.com/eve70a/CONTACT, ``examples/fastsim.inp`` / ``fastsim.ref_out``, commit
d431cdb), case 5: FASTSIM with the parabolic traction bound on a 200 x 200 grid,
Hertzian patch a = 8 mm, b = 4 mm, N = 82 kN, mu = 0.3, G = 82 GPa, nu = 0.28,
creepages xi = 0, eta = -6.25e-4, phi = 6.25e-4 /mm. Published: Fy = -1.564e4 N,
Mz = -3.798e4 N mm, with its flexibilities FLX1..3 = 4.937e-5, 5.152e-5,
4.090e-5 mm^3/N (printed in the same output). Its 40 x 40 case gives -1.505e4 N,
so its own grid error is several percent at 40 x 40 and still ~1 % at 200 x 200.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcosim.fmus.wheelrail.fastsim import (
    N_STEPS,
    N_STRIPS,
    fastsim,
    flexibilities,
)
from railcosim.fmus.wheelrail.kalker import kalker_coefficients

A, B, N, MU, G, NU = 8e-3, 4e-3, 82e3, 0.3, 82e9, 0.28
XI, ETA, PHI = 0.0, -6.25e-4, 0.625          # phi: 6.25e-4 /mm
FY_CONTACT, MZ_CONTACT = -1.564e4, -3.798e1  # N, N m
FLX_CONTACT = (4.937e-14, 5.152e-14, 4.090e-14)  # mm^3/N -> m^3/N (m/Pa)


def kalker_flexibilities(a: float = A, b: float = B) -> tuple[float, float, float]:
    """Kalker's L1, L2, L3 from the project's Kalker coefficients (C-21a), directly."""
    c11, c22, c23, _, _ = (np.atleast_1d(v)[0] for v in kalker_coefficients(np.array([a / b]),
                                                                          NU))
    return (8 * a / (3 * G * c11), 8 * a / (3 * G * c22),
            math.pi * a * math.sqrt(a / b) / (4 * G * c23))


@pytest.mark.parametrize("n, tol", [(100, 0.015), (400, 0.012)])
def test_contact_fastsim_example_with_its_flexibilities(n, tol):
    _, fy, mz = fastsim(A, B, XI, ETA, PHI, *FLX_CONTACT, MU * N, n, n)
    assert fy == pytest.approx(FY_CONTACT, rel=tol)
    assert mz == pytest.approx(MZ_CONTACT, rel=tol)


def test_contact_fastsim_example_with_kalkers_flexibilities():
    """Our flexibilities (Kalker's formulas, the project's C_ij) differ from CONTACT's by
    up to 1.4 % (its blended flexibilities); the forces then stay within 2.5 %."""
    flx = kalker_flexibilities()
    for ours, theirs in zip(flx, FLX_CONTACT, strict=True):
        assert ours == pytest.approx(theirs, rel=0.015)
    _, fy, mz = fastsim(A, B, XI, ETA, PHI, *flx, MU * N, 400, 400)
    assert fy == pytest.approx(FY_CONTACT, rel=0.025)
    assert mz == pytest.approx(MZ_CONTACT, rel=0.02)
    # the step-path grid against the converged FASTSIM: its discretisation error
    _, fy_s, mz_s = fastsim(A, B, XI, ETA, PHI, *flx, MU * N, N_STRIPS, N_STEPS)
    assert fy_s == pytest.approx(fy, rel=0.02)
    assert mz_s == pytest.approx(mz, rel=0.02)


@pytest.mark.parametrize("ratio", [0.3, 1.0, 2.0, 5.0])
def test_linear_limit_is_kalkers_coefficients(ratio):
    """Small creepage: Fx = -G ab C11 xi, Fy = -G ab (C22 eta + sqrt(ab) C23 phi)."""
    a, b = 6e-3 * math.sqrt(ratio), 6e-3 / math.sqrt(ratio)
    c11, c22, c23, _, _ = (np.atleast_1d(v)[0]
                           for v in kalker_coefficients(np.array([a / b]), NU))
    flx = kalker_flexibilities(a, b)
    gab, s = G * a * b, 1e-7
    big = 1e6 * gab * s  # friction bound far above the linear forces: adhesion almost everywhere
    fx, _, _ = fastsim(a, b, s, 0.0, 0.0, *flx, big, N_STRIPS, N_STEPS)
    assert fx == pytest.approx(-gab * c11 * s, rel=5e-3)
    _, fy, _ = fastsim(a, b, 0.0, s, 0.0, *flx, big, N_STRIPS, N_STEPS)
    assert fy == pytest.approx(-gab * c22 * s, rel=5e-3)
    _, fy, _ = fastsim(a, b, 0.0, 0.0, s / a, *flx, big, N_STRIPS, N_STEPS)
    assert fy == pytest.approx(-gab * math.sqrt(a * b) * c23 * s / a, rel=5e-3)


def test_full_slip_saturates_at_mu_n():
    """Large creepage: the resultant is mu N. Its direction is FASTSIM's (the trial
    traction's, ``(xi/L1, eta/L2)``), not the creepage's when ``L1 != L2``: a known
    property of the simplified theory (model.md §2.4)."""
    flx = kalker_flexibilities()
    for xi, eta in ((0.05, 0.0), (0.0, -0.05), (0.03, 0.04)):
        fx, fy, _ = fastsim(A, B, xi, eta, 0.0, *flx, MU * N, 60, 60)
        assert math.hypot(fx, fy) == pytest.approx(MU * N, rel=0.01)
        assert math.atan2(-fy, -fx) == pytest.approx(math.atan2(eta / flx[1], xi / flx[0]),
                                                     abs=1e-9)


def test_flexibilities_from_the_per_load_coefficients():
    """``flexibilities`` (from geometry_table's per-load k's) equals Kalker's formulas."""
    c11, c22, c23, _, _ = (np.atleast_1d(v)[0] for v in kalker_coefficients(np.array([2.0]),
                                                                          NU))
    n = 1.0e5
    c = n ** (1 / 3)
    ca, cb = 8e-3 / c, 4e-3 / c
    ab = ca * cb
    got = flexibilities(ca, cb, G * ab * c11, G * ab * c22, G * ab ** 1.5 * c23, c)
    np.testing.assert_allclose(got, kalker_flexibilities(), rtol=1e-12)
