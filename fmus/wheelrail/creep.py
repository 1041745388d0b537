"""Creepages, Kalker's linear creep law and the cubic saturation (model.md §2.4, C-17..C-22).

Numpy + ``common/jit.py`` (bundled into WheelRail.fmu). The run-time functions are
:func:`~..common.jit.jitable`: the numpy path of ``contact_procedure`` calls them
with arrays (one element per contact patch, broadcasting), the compiled kernel of
``contact_kernels`` with scalars. Contact frame of a patch (right-handed): ``x``
forward, ``n`` the normal along which the rail pushes the wheel (up and toward the
track centre for a positive contact angle), ``t = n x x`` the lateral tangent,
whose horizontal component points to ``+y`` for both wheels (model.md §2.4).
"""

from __future__ import annotations

import numpy as np

from ..common.jit import jitable


@jitable
def absolute_yaw_rate(dpsi, V, kappa):
    """Yaw rate of the wheelset in the track plane, ``dpsi/dt + V kappa`` [rad/s] (§2.4)."""
    return dpsi + V * kappa


@jitable
def creepages(V, omega, r, arm, side, delta, e_dot, psi, yaw_rate_abs):
    """Longitudinal, lateral and spin creepage of a patch (model.md C-17..C-19).

    Parameters
    ----------
    V : forward speed [m/s] (> 0)
    omega : wheelset spin speed [rad/s] (> 0 rolling forward)
    r : rolling radius at the patch [m]
    arm : lateral distance of the patch from the wheelset centre [m] (> 0)
    side : +1 left wheel, -1 right wheel
    delta : contact angle [rad] (model.md §0 sign)
    e_dot : lateral velocity of the wheelset relative to that wheel's rail [m/s]
    psi : wheelset yaw from the local tangent [rad]
    yaw_rate_abs : absolute yaw rate of the wheelset, dpsi/dt + V*kappa [rad/s]

    Returns
    -------
    xi_x, xi_t [-], phi [1/m]: wheel-minus-rail slip velocities over V.
    """
    cd = np.cos(delta)
    xi_x = (V - r * omega - side * arm * yaw_rate_abs) / V
    xi_t = (e_dot / V - psi) / cd
    phi = (yaw_rate_abs * cd - side * omega * np.sin(delta)) / V
    return xi_x, xi_t, phi


def saturation(beta):
    """Cubic saturation ratio F/(mu N) = beta - beta^2/3 + beta^3/27, 1 for beta >= 3 (C-21).

    The law as written; the run time uses its branch-free quotient
    :func:`saturation_scale`, which the tests hold against this form.
    """
    b = np.minimum(np.asarray(beta, dtype=float), 3.0)
    return b - b * b / 3.0 + b * b * b / 27.0


@jitable
def saturation_scale(beta):
    """``S(beta)/beta`` (C-21, C-22): ``1 - beta/3 + beta^2/27`` below 3, ``1/beta`` above.

    Written without branches: the polynomial at ``min(beta, 3)`` (1/3 at 3) times
    ``3/max(beta, 3)``.
    """
    b = np.minimum(beta, 3.0)
    return (1.0 + b * (b / 27.0 - 1.0 / 3.0)) * (3.0 / np.maximum(beta, 3.0))


@jitable
def kalker_forces(f11, f22, f23, xi_x, xi_t, phi):
    """Kalker's linear law (C-20): tangential forces ``Fx = -f11 xi_x``,
    ``Ft = -f22 xi_t - f23 phi`` on the wheel, coefficients at the patch's load."""
    return -f11 * xi_x, -f22 * xi_t - f23 * phi


@jitable
def kalker_slopes(k11, k22, k23, xi_x, xi_t, phi):
    """Kalker's linear law (C-20) per power of the normal force at fixed creepages.

    With the coefficients per load power of ``geometry_table.patch_coefficients``
    (``f11 = k11 N^(2/3)``, ``f22 = k22 N^(2/3)``, ``f23 = k23 N``) the unsaturated
    forces on the wheel are ``Fx = sx N^(2/3)`` and ``Ft = st N^(2/3) + sp N``;
    returns ``(sx, st, sp)``. The normal-force fixed point evaluates the law in this
    form, the creepage products taken out of its loop (:func:`kalker_cubic`); it is
    :func:`kalker_forces` with the products associated the other way, so the two
    differ in the last bit. The rate derivatives keep that form: moving them to this
    one changes the demo's summary by up to 2.5e-7 relative (model.md §2.5).
    """
    return -k11 * xi_x, -k22 * xi_t, -k23 * phi


@jitable
def kalker_cubic(sx, st, sp, n, mu):
    """Kalker's law at normal force ``n > 0`` saturated by the cubic law (C-20..C-22).

    ``sx, st, sp`` from :func:`kalker_slopes`. With ``beta = |(Fx, Ft)| / (mu n)``
    every force is scaled by ``s = S(beta)/beta``. Returns ``(Fx/n, Ft/n, s, n^(2/3))``
    (the saturated force ratios, the scale and the load power the spin moment needs,
    :func:`kalker_spin_ratio`).
    """
    c = np.cbrt(n)
    n23 = c * c
    fx = sx * n23
    ft = st * n23 + sp * n
    scale = saturation_scale(np.hypot(fx, ft) / (mu * n))
    return fx * scale / n, ft * scale / n, scale, n23


@jitable
def kalker_spin_ratio(k23, k33, xi_t, phi, n, n23, scale):
    """Saturated spin moment per normal force ``Mn/n`` (C-20, C-22).

    ``Mn = f23 xi_t - f33 phi`` with ``f23 = k23 n``, ``f33 = k33 n^(4/3)``, scaled by
    the ``scale`` of :func:`kalker_cubic` at the same ``n``.
    """
    return (k23 * n * xi_t - k33 * n23 * n23 * phi) * scale / n
