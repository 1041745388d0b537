"""Hertz contact ellipse from principal relative curvatures and normal load (model.md C-10..C-13).

Numpy only (bundled into WheelRail.fmu). The complete elliptic integrals are
computed with the arithmetic-geometric mean (exact to rounding after a few
iterations), and the eccentricity is found by bisection on the Hertz
curvature-ratio relation: no fitted shortcut.
"""

from __future__ import annotations

import numpy as np

from ..common.jit import jitable

#: AGM iterations: convergence is quadratic; 12 reach rounding for m <= 1 - 1e-12.
_AGM_ITER = 12


def ellip_ke(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Complete elliptic integrals K(m), E(m) of parameter ``m = e**2`` in [0, 1).

    AGM: ``K = pi/(2*M(1, sqrt(1-m)))`` and
    ``E = K*(1 - sum_n 2**(n-1) c_n**2)``, ``c_0**2 = m`` (Abramowitz & Stegun 17.6).
    """
    m = np.asarray(m, dtype=float)
    a = np.ones_like(m)
    b = np.sqrt(1.0 - m)
    s = 0.5 * m  # 2**-1 * c_0**2
    p = 0.5
    for _ in range(_AGM_ITER):
        c = 0.5 * (a - b)
        a, b = 0.5 * (a + b), np.sqrt(a * b)
        p *= 2.0
        s = s + p * c * c
    k = np.pi / (2.0 * a)
    return k, k * (1.0 - s)


def effective_modulus(young: float, poisson: float) -> float:
    """Contact modulus E* [Pa] of two bodies of the same material: E / (2 (1 - nu^2))."""
    return young / (2.0 * (1.0 - poisson * poisson))


def _ratio(k: np.ndarray) -> np.ndarray:
    """B'/A' (>= 1) for axis ratio k = b/a <= 1 (Johnson 1985, eq. 4.39)."""
    m = 1.0 - k * k
    kk, ee = ellip_ke(m)
    return (ee / (k * k) - kk) / np.maximum(kk - ee, 1e-300)


def hertz_shape(a_curv: np.ndarray, b_curv: np.ndarray, e_star: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Semi-axes per unit load^(1/3): ``a = ca*N**(1/3)`` (rolling), ``b = cb*N**(1/3)``.

    Parameters
    ----------
    a_curv : relative curvature sum A in the rolling direction [1/m] (> 0)
    b_curv : relative curvature sum B in the lateral direction [1/m] (> 0)
    e_star : contact modulus E* [Pa]

    Returns
    -------
    ca, cb : [m / N^(1/3)], semi-axis along x (rolling) and along y (lateral)

    Notes
    -----
    With ``a1 >= b1`` the semi-axes along the smaller curvature ``A'`` and the
    larger ``B'``, ``k = b1/a1``, ``m = 1 - k**2`` (model.md C-11, C-12):
    ``B'/A' = (E(m)/k**2 - K(m)) / (K(m) - E(m))`` and
    ``a1**3 = 3 N (K - E) / (2 pi E* m A')``.
    """
    A = np.asarray(a_curv, dtype=float)
    B = np.asarray(b_curv, dtype=float)
    if np.any(~np.isfinite(A) | ~np.isfinite(B) | (A <= 0) | (B <= 0)):
        raise ValueError("hertz_shape: curvature sums must be finite and > 0")
    lo_c = np.minimum(A, B)
    hi_c = np.maximum(A, B)
    target = hi_c / lo_c
    # bisection on log k in (1e-4, 1]: ratio(k) decreases monotonically from inf to 1
    lo = np.full(A.shape, np.log(1e-4))
    hi = np.zeros(A.shape)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        r = _ratio(np.exp(mid))
        too_round = r < target  # k too large
        hi = np.where(too_round, mid, hi)
        lo = np.where(too_round, lo, mid)
    k = np.exp(0.5 * (lo + hi))
    # near-circular: B'/A' = 1 + 3m/4 + O(m^2); the ratio's cancellation error exceeds
    # that below m ~ 1e-8, so snap to the circle (axis error < 1e-8)
    k = np.where(target <= 1.0 + 1e-8, 1.0, k)
    m = 1.0 - k * k
    kk, ee = ellip_ke(m)
    small = m < 1e-8
    # circular limit: (K - E)/m -> pi/4
    km = np.where(small, np.pi / 4.0, (kk - ee) / np.where(small, 1.0, m))
    a1 = (3.0 * km / (2.0 * np.pi * e_star * lo_c)) ** (1.0 / 3.0)
    b1 = k * a1
    along_x_major = A <= B
    ca = np.where(along_x_major, a1, b1)
    cb = np.where(along_x_major, b1, a1)
    return ca, cb


def hertz(a_curv, b_curv, normal_force, young: float = 2.1e11, poisson: float = 0.28):
    """Semi-axes ``(a, b)`` [m] of the contact ellipse for load ``normal_force`` [N] (> 0).

    ``a`` along the rolling direction, ``b`` lateral (model.md C-13).
    """
    n = np.asarray(normal_force, dtype=float)
    ca, cb = hertz_shape(a_curv, b_curv, effective_modulus(young, poisson))
    c = np.cbrt(np.maximum(n, 0.0))
    return ca * c, cb * c


@jitable
def contact_area(ca, cb, normal_force):
    """Area ``pi*a*b`` [m^2] of the Hertz ellipse of a patch (model.md C-13a), 0 unloaded.

    ``ca``, ``cb``: the semi-axes per unit load^(1/3) [m/N^(1/3)] of :func:`hertz_shape`
    (the geometry table's ``ca``, ``cb``); ``normal_force`` [N], clamped at 0 (a patch
    without contact has no area). ``a*b`` scales as ``N**(2/3)``.
    """
    c = np.cbrt(np.maximum(normal_force, 0.0))
    return np.pi * ca * cb * c * c
