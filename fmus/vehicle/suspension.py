"""Suspension element laws of the vehicle (model.md §3.4, equations V-4 ... V-8).

Pure numpy functions, vectorised over elements. Sign convention: every function
returns the force (moment) *exerted by the element on the body whose deflection is
the argument*, i.e. a restoring force ``-k*delta`` for a linear spring. The
element rows of both paths (``terms.element_magnitudes``) evaluate the
linear laws with the coefficients of :func:`spring_pair_coefficients`; the
friction damper's law is also compiled into the kernels (``common/jit.py``
``jitable``: array-agnostic).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..common.jit import jitable


def hardening_shape(
    delta: np.ndarray | float,
    breakpoints: Sequence[float] = (),
    slope_ratios: Sequence[float] = (),
) -> np.ndarray:
    """Piecewise-linear, odd hardening law normalised by the base stiffness (V-4).

    ``H(delta) = sign(delta) * [|delta| + sum_n (r_n - r_{n-1}) * max(|delta| - d_n, 0)]``
    with ``r_0 = 1``: slope 1 up to the first breakpoint ``d_1``, slope ``r_n``
    beyond ``d_n``. The spring force is ``k * H(delta)``.

    Parameters
    ----------
    delta : spring deflection [m]
    breakpoints : d_1 < d_2 < ... [m] (empty: linear)
    slope_ratios : r_1, r_2, ... [-], slope beyond each breakpoint / base slope
    """
    d = np.asarray(delta, dtype=float)
    if not breakpoints:
        return d
    mag = np.abs(d)
    out = mag.copy()
    prev = 1.0
    for dn, rn in zip(breakpoints, slope_ratios, strict=True):
        out += (rn - prev) * np.maximum(mag - dn, 0.0)
        prev = rn
    return np.sign(d) * out


def spring_damper_force(
    k: float,
    c: float,
    delta: np.ndarray | float,
    delta_dot: np.ndarray | float,
    breakpoints: Sequence[float] = (),
    slope_ratios: Sequence[float] = (),
    n: int = 1,
) -> np.ndarray:
    """Force of ``n`` identical parallel spring-dampers on the body deflected by delta (V-5).

    ``F = -n * (k * H(delta) + c * delta_dot)``

    Parameters
    ----------
    k : stiffness of one spring [N/m]
    c : damping of one damper [N.s/m]
    delta, delta_dot : deflection [m] and its rate [m/s]
    n : number of elements in parallel (2 for a left/right pair)
    """
    return -n * (k * hardening_shape(delta, breakpoints, slope_ratios)
                 + c * np.asarray(delta_dot, dtype=float))


def spring_pair_coefficients(k: float, c: float, d: float) -> tuple[float, float]:
    """Rotational stiffness and damping of two spring-dampers at lateral +/- d (V-6, V-8).

    A rotation ``theta`` deflects the two by ``-+d*theta``; each pushes back at arm
    ``d``: stiffness ``2*k*d^2`` [N.m/rad], damping ``2*c*d^2`` [N.m.s/rad]. The
    primary yaw pair (k_px, c_px, d_p) and the secondary vertical pair in roll
    (k_sz, c_sz, d_s).
    """
    return 2.0 * k * d**2, 2.0 * c * d**2


def yaw_spring_pair_moment(
    k_x: float,
    c_x: float,
    d: float,
    dpsi: np.ndarray | float,
    dpsi_dot: np.ndarray | float,
    breakpoints: Sequence[float] = (),
    slope_ratios: Sequence[float] = (),
) -> np.ndarray:
    """Yaw moment of two longitudinal spring-dampers at lateral +/- d (V-6).

    A relative yaw ``dpsi`` stretches the left spring by ``-d*dpsi`` and the right by
    ``+d*dpsi`` (x forward, y left); each pushes back with ``k_x*H(d*dpsi)`` at arm
    ``d``: ``M = -2*d*(k_x*H(d*dpsi) + c_x*d*dpsi_dot) = -(k_psi*H(d*dpsi)/d +
    c_psi*dpsi_dot)`` with the pair's :func:`spring_pair_coefficients` ``k_psi =
    2*k_x*d^2``, ``c_psi = 2*c_x*d^2``. Linear: ``-(k_psi*dpsi + c_psi*dpsi_dot)``, as
    the linear element rows evaluate it (``terms.element_magnitudes``, the
    affine form of V-24).

    Parameters
    ----------
    k_x : stiffness of one longitudinal spring [N/m]
    c_x : damping of one longitudinal damper [N.s/m]
    d : half lateral spacing of the pair [m]
    dpsi, dpsi_dot : relative yaw [rad] and its rate [rad/s]
    """
    k_psi, c_psi = spring_pair_coefficients(k_x, c_x, d)
    dpsi, dpsi_dot = np.asarray(dpsi, dtype=float), np.asarray(dpsi_dot, dtype=float)
    if not breakpoints:
        return -(k_psi * dpsi + c_psi * dpsi_dot)
    # the hardening acts on each spring's deflection d*dpsi
    return -(k_psi * (hardening_shape(d * dpsi, breakpoints, slope_ratios) / d)
             + c_psi * dpsi_dot)


@jitable
def friction_damper_moment(
    T_o: float, c_o: float, omega_rel: np.ndarray | float
) -> np.ndarray:
    """Centre-plate yaw friction damper: Coulomb torque with a viscous band (V-7).

    ``M = -clip(c_o * omega_rel, -T_o, T_o)``: viscous with coefficient ``c_o`` for
    ``|omega_rel| < T_o/c_o`` (the band), Coulomb ``-T_o*sign(omega_rel)`` outside.

    Parameters
    ----------
    T_o : breakaway torque [N.m]
    c_o : viscous coefficient inside the band [N.m.s/rad]
    omega_rel : truck yaw rate relative to the carbody [rad/s]
    """
    return np.minimum(np.maximum(-c_o * omega_rel, -T_o), T_o)  # = -clip(...): symmetric
