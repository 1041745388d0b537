"""Hertz ellipse: circular case, elliptic integrals, the classical m/n coefficient table."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import ellipe, ellipk

from railcosim.fmus.wheelrail.hertz import (
    contact_area,
    effective_modulus,
    ellip_ke,
    hertz,
    hertz_shape,
)

E, NU = 2.1e11, 0.28


def test_elliptic_integrals_match_scipy():
    m = np.array([0.0, 1e-6, 0.1, 0.5, 0.9, 0.99, 0.999999])
    k, e = ellip_ke(m)
    np.testing.assert_allclose(k, ellipk(m), rtol=1e-13)
    np.testing.assert_allclose(e, ellipe(m), rtol=1e-13)


def test_circular_contact_is_textbook():
    # sphere of radius R on a plane-equivalent: A = B = 1/(2R); a^3 = 3 N R / (4 E*)
    R, N = 0.3, 50e3
    a, b = hertz(np.array([0.5 / R]), np.array([0.5 / R]), np.array([N]), E, NU)
    ref = (3 * N * R / (4 * effective_modulus(E, NU))) ** (1 / 3)
    assert a[0] == pytest.approx(b[0], rel=1e-12)
    assert a[0] == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("theta_deg, m_ref, n_ref", [
    (30, 2.731, 0.493), (45, 1.926, 0.604), (60, 1.486, 0.717), (80, 1.128, 0.893)])
def test_classical_hertz_coefficients(theta_deg, m_ref, n_ref):
    # Timoshenko & Goodier: a = m*(3 N (1-nu^2) / (2 E (A+B)))^(1/3), b = n*(...),
    # cos(theta) = (B - A)/(A + B)
    ssum, N = 10.0, 1.0e4
    c = math.cos(math.radians(theta_deg))
    A, B = 0.5 * ssum * (1 - c), 0.5 * ssum * (1 + c)
    a, b = hertz(np.array([A]), np.array([B]), np.array([N]), E, NU)
    base = (3 * N * (1 - NU ** 2) / (2 * E * ssum)) ** (1 / 3)
    assert a[0] / base == pytest.approx(m_ref, rel=3e-3)
    assert b[0] / base == pytest.approx(n_ref, rel=3e-3)


def test_axis_ratio_relation_and_orientation():
    # independent check of the Hertz relation with scipy's integrals, both orientations
    for k_ref in (0.1, 0.35, 0.8):
        m = 1 - k_ref ** 2
        ratio = (ellipe(m) / k_ref ** 2 - ellipk(m)) / (ellipk(m) - ellipe(m))
        ca, cb = hertz_shape(np.array([1.0]), np.array([ratio]), 1e11)
        assert cb[0] / ca[0] == pytest.approx(k_ref, rel=1e-9)  # long axis along x (A < B)
        ca, cb = hertz_shape(np.array([ratio]), np.array([1.0]), 1e11)
        assert ca[0] / cb[0] == pytest.approx(k_ref, rel=1e-9)


def test_load_scaling_and_bad_input():
    a1, _ = hertz(np.array([2.0]), np.array([5.0]), np.array([1e4]))
    a8, _ = hertz(np.array([2.0]), np.array([5.0]), np.array([8e4]))
    assert a8[0] / a1[0] == pytest.approx(2.0, rel=1e-12)
    with pytest.raises(ValueError, match="curvature sums"):
        hertz_shape(np.array([0.0]), np.array([1.0]), 1e11)



def test_contact_area_is_pi_a_b_and_zero_unloaded():
    """The patch area of C-13a: circular contact, a^3 = 3 N R / (4 E*) as above, gives
    pi a^2, scaling as N^(2/3); no load, no area (the shape from hertz_shape)."""
    R, N = 0.3, 50e3
    ca, cb = hertz_shape(np.array([0.5 / R]), np.array([0.5 / R]), effective_modulus(E, NU))
    a = (3 * N * R / (4 * effective_modulus(E, NU))) ** (1 / 3)
    assert contact_area(ca, cb, N)[0] == pytest.approx(math.pi * a * a, rel=1e-12)
    assert contact_area(ca, cb, 8 * N)[0] == pytest.approx(4 * math.pi * a * a, rel=1e-12)
    np.testing.assert_array_equal(contact_area(ca, cb, np.array([0.0, -5.0])), [0.0, 0.0])
