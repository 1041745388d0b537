"""Interaxle coupling and the forced-steering law (model.md §3.5, equations V-9 ... V-12).

All quantities are per truck (arrays of length 2: front, rear), in the truck's
track-following frame. ``Y`` and ``Psi`` are the lateral position and yaw of the
leading (``_l``) and trailing (``_t``) wheelsets *in the truck frame*, i.e. the
track-following values plus the curving offsets of V-2/V-3.

:func:`interaxle_deflections` and :func:`steering_offset` are array-agnostic and the
one form both paths run (numpy with arrays, the compiled kernels with scalars;
``common/jit.py`` ``jitable``).
"""

from __future__ import annotations

import numpy as np

from ..common.jit import jitable


@jitable
def interaxle_deflections(
    Y_l: np.ndarray, Y_t: np.ndarray, Psi_l: np.ndarray, Psi_t: np.ndarray, b: float
) -> tuple[np.ndarray, np.ndarray]:
    """Bending and shear deflections of the interaxle coupling (V-9).

    ``Delta_b = Psi_l - Psi_t`` (relative yaw) and
    ``Delta_s = (Y_l - Y_t) - b*(Psi_l + Psi_t)`` (zero for any rigid translation or
    rotation of the wheelset pair).

    Parameters
    ----------
    Y_l, Y_t : lateral positions of leading/trailing wheelset in the truck frame [m]
    Psi_l, Psi_t : their yaw angles in the truck frame [rad]
    b : half wheelbase [m]
    """
    return Psi_l - Psi_t, (Y_l - Y_t) - b * (Psi_l + Psi_t)


@jitable
def steering_offset(
    Y_l: np.ndarray,
    Y_t: np.ndarray,
    y_T: np.ndarray,
    dtheta_Tc: np.ndarray,
    psi_c: float,
    sign: np.ndarray,
    b: float,
    G: float,
) -> np.ndarray:
    """Yaw offset commanded by the forced-steering linkage, in series with k_b2 (V-10).

    ``gamma = sign*2G*beta + 2*(G+1)/b * dbar`` with

    * ``beta = (Y_l - Y_t)/(2b) + dtheta_Tc - psi_c``: yaw of the wheelset-pair chord
      relative to the carbody (absolute angles; ``dtheta_Tc`` is the heading of the
      truck station relative to the carbody station, V-3),
    * ``dbar = (Y_l + Y_t)/2 - y_T``: mean primary lateral deflection of the pair,
    * ``sign = +1`` front truck, ``-1`` rear truck (mirror image, applied to the first
      term only).

    In a steady curve with every body on its kinematic position, ``beta = sign*l_s*kappa``
    and ``dbar = 0``, so ``gamma = 2*G*l_s*kappa = 2*b*kappa`` for G = b/l_s: the
    radial relative yaw of the two wheelsets, for both trucks.

    Parameters
    ----------
    Y_l, Y_t : wheelset lateral positions in the truck frame [m]
    y_T : truck lateral displacement [m]
    dtheta_Tc : heading of the truck station minus that of the carbody station [rad]
    psi_c : carbody yaw [rad]
    sign : +1 front, -1 rear (:func:`truck_sign`)
    b : half wheelbase [m]
    G : steering gain [-]
    """
    beta = (Y_l - Y_t) / (2.0 * b) + dtheta_Tc - psi_c
    dbar = 0.5 * (Y_l + Y_t) - y_T
    return sign * 2.0 * G * beta + 2.0 * (G + 1.0) / b * dbar


@jitable
def truck_sign(j: int) -> float:
    """``sign`` of truck ``j`` in :func:`steering_offset`: +1 front (0), -1 rear (1)."""
    return 1.0 - 2.0 * j


def steering_offset_gradient(
    sign: np.ndarray, b: float, G: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Partial derivatives of :func:`steering_offset` (V-11).

    Returns ``(d/dY_l, d/dY_t, d/dy_T, d/dpsi_c)``; the linkage's generalized forces
    on these coordinates are ``+k_b2*e_b*d gamma/dq`` (V-12).
    """
    g_l = sign * G / b + (G + 1.0) / b
    g_t = -sign * G / b + (G + 1.0) / b
    g_T = np.full_like(sign, -2.0 * (G + 1.0) / b, dtype=float)
    g_c = -2.0 * sign * G
    return g_l, g_t, g_T, g_c
