"""Wear and safety indices (model.md §2.6, C-34, C-35).

Numpy + ``common/jit.py`` (bundled into WheelRail.fmu): :func:`~..common.jit.jitable`
functions, called with arrays by the numpy path (``contact_procedure``) and with
scalars by the compiled kernel (``contact_kernels``).
"""

from __future__ import annotations

import numpy as np

from ..common.jit import jitable

#: contact angle above which a wheel over its Nadal limit counts as climbing [rad]
CLIMB_ANGLE = np.pi / 4


@jitable
def contact_work(fx, ft, xi_x, xi_t):
    """Contact work per unit distance of one patch [N = J/m], >= 0 (C-34).

    The paper's wear index: the dot product of the creep-force vector and the
    creepage vector. Forces on the wheel oppose the wheel-minus-rail creepage, so
    the energy dissipated per metre travelled is ``-(Fx*xi_x + Ft*xi_t)``. The
    spin moment times spin creepage is not included (the paper's index is
    force x creepage; the spin part is reported separately by nobody, and is
    small for tread contact).
    """
    return -(fx * xi_x + ft * xi_t)


@jitable
def nadal_limit(delta, mu):
    """Nadal's flange-climb L/V limit ``(tan d - mu)/(1 + mu tan d)`` (C-35).

    Evaluated at the steepest loaded contact angle of the wheel; for tread
    contact (small angle) it is negative, which is why the derailment flag only
    uses it where the contact angle exceeds 45 deg (:func:`wheel_indices`).
    """
    t = np.tan(delta)
    return (t - mu) / (1.0 + mu * t)


@jitable
def wheel_indices(fy_wheel, side, Q, delta_max, mu):
    """``(Y, L/V, Nadal limit, climbing)`` of a wheel (C-35).

    ``fy_wheel``: lateral force of the rail on the wheel (+y), ``side`` +1 left, -1
    right, ``Q`` the wheel load, ``delta_max`` the steepest loaded contact angle.
    ``Y`` is positive toward the track centre (the flange-force sense); the wheel
    climbs when its ``L/V`` exceeds the limit at a contact steeper than 45 deg.
    """
    Y = -side * fy_wheel
    lv = Y / Q
    nadal = nadal_limit(delta_max, mu)
    return Y, lv, nadal, (lv > nadal) & (delta_max > CLIMB_ANGLE)
