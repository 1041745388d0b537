"""FASTSIM: Kalker's simplified theory of rolling contact, per patch (model.md §2.4, C-21a..C-21c).

Numpy + ``common/jit.py`` (bundled into WheelRail.fmu; compiled on the step path
like the rest of the contact). One elliptic patch with semi-axes ``a`` (rolling
direction ``x``) and ``b`` (lateral ``y``), creepages ``xi`` (longitudinal),
``eta`` (lateral) and spin ``phi`` [1/m] in Kalker's convention (the project's:
``Fx = -f11 xi`` in the linear limit, model.md C-20). The surface displacement
is ``L`` times the traction, with the three flexibilities chosen so that the
linear limit gives Kalker's coefficients exactly (C-21a):

    L1 = 8a / (3 G C11),   L2 = 8a / (3 G C22),   L3 = pi a sqrt(a/b) / (4 G C23)

In steady rolling, along each lateral strip ``y``, from the leading edge
``x = a_y = a sqrt(1 - y^2/b^2)`` backwards, adhesion integrates the rigid slip
``(xi - phi y, eta + phi x)``, each part with its flexibility (C-21b):

    px(x) = -(xi/L1 - phi y/L3)(a_y - x),  py(x) = -eta (a_y - x)/L2 - phi (a_y^2 - x^2)/(2 L3)

step by step; wherever the traction exceeds the bound ``mu p(x, y)`` of the
parabolic pressure ``p = 2N/(pi a b) (1 - x^2/a^2 - y^2/b^2)`` it slides and is
set to the bound in the direction of the trial traction (C-21c). Forces
``Fx, Fy`` and the spin moment ``Mz = int (x py - y px)`` on the wheel, by the
midpoint rule: tractions at element centres along each strip, midpoint strips
in ``y`` (exact for the linear adhesion tractions along a strip). The spin
enters both directions with its own flexibility ``L3`` (three-flexibility form).

The compiled contact kernel calls :func:`patch_forces` (after editing this module in
a source tree, clear the kernel's numba cache: ``contact_kernels``).
"""

from __future__ import annotations

import math

import numpy as np

from ..common.jit import njit

#: strips across the patch and steps along each strip of the step-path evaluation
N_STRIPS = 12
N_STEPS = 12


@njit
def flexibilities(ca: float, cb: float, k11: float, k22: float, k23: float,
                  c: float) -> tuple[float, float, float]:
    """``L1, L2, L3`` [m/Pa] at load ``N = c^3`` from the per-load coefficients (C-21a).

    ``ca, cb``: semi-axes per ``N^(1/3)``; ``k11, k22`` = ``G ab C11, G ab C22`` per
    ``N^(2/3)``; ``k23 = G (ab)^1.5 C23`` per ``N`` (``geometry_table.patch_coefficients``).
    """
    a = ca * c
    ab = ca * cb
    l1 = 8.0 * a * ab / (3.0 * k11)                       # G C11 = k11 / (ca cb)
    l2 = 8.0 * a * ab / (3.0 * k22)
    l3 = math.pi * a * math.sqrt(ca / cb) * ab ** 1.5 / (4.0 * k23)
    return l1, l2, l3


@njit
def fastsim(a: float, b: float, xi: float, eta: float, phi: float, l1: float, l2: float,
            l3: float, mu_n: float, n_strips: int, n_steps: int
            ) -> tuple[float, float, float]:
    """``(Fx, Fy, Mz)`` on the wheel of one patch (C-21b, C-21c); zero for ``mu_n <= 0``."""
    if mu_n <= 0.0 or a <= 0.0 or b <= 0.0:
        return 0.0, 0.0, 0.0
    p0 = 2.0 * mu_n / (math.pi * a * b)          # bound at the centre: mu * peak pressure
    dy = 2.0 * b / n_strips
    fx = fy = mz = 0.0
    for j in range(n_strips):
        y = -b + (j + 0.5) * dy
        ay = a * math.sqrt(1.0 - (y / b) ** 2)
        dx = 2.0 * ay / n_steps
        gx = xi / l1 - phi * y / l3               # d(px)/d(-x) in adhesion
        gy = eta / l2
        gs = phi / (2.0 * l3)
        by = p0 * (1.0 - (y / b) ** 2)            # bound at x = 0 on this strip
        px = py = 0.0
        x0 = ay                                   # tractions at element centres x
        sx = sy = sm = 0.0
        for i in range(n_steps):
            x = ay - (i + 0.5) * dx
            h = x0 - x
            px -= gx * h
            py -= (gy + gs * (x0 + x)) * h
            bound = max(by - p0 * (x / a) ** 2, 0.0)
            t2 = px * px + py * py
            if t2 > bound * bound:
                f = bound / math.sqrt(t2)
                px *= f
                py *= f
            sx += px
            sy += py
            sm += x * py - y * px
            x0 = x
        fx += sx * dx
        fy += sy * dx
        mz += sm * dx
    return fx * dy, fy * dy, mz * dy


@njit
def patch_forces(ca: float, cb: float, k11: float, k22: float, k23: float, npk: float,
                 xi: float, eta: float, phi: float, mu: float) -> tuple[float, float, float]:
    """``(Fx, Ft, Mn)`` of a patch at normal force ``npk`` by FASTSIM (step-path grid)."""
    c = np.cbrt(npk)
    l1, l2, l3 = flexibilities(ca, cb, k11, k22, k23, c)
    return fastsim(ca * c, cb * c, xi, eta, phi, l1, l2, l3, mu * npk, N_STRIPS, N_STEPS)

