"""Fixed-step RK4 sub-stepping inside one communication step (model.md §3.8, V-22).

The inputs are held over ``[t0, t0 + h]``; the step is cut into ``n`` equal
sub-steps of at most ``h_sub`` and of at most :func:`contact_step_limit` (the
stiffness of the optional contact derivatives); sub-step ``k`` starts at ``t0 + k*(h/n)`` (never
accumulated). After every sub-step the state is checked against its physical
bounds (:func:`eom.check_state`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .affine import affine_step
from .eom import (
    FrameTerms,
    VehicleInputs,
    check_state,
    derivatives_prepared,
    frame_terms,
    structure,
)
from .layout import N_POS, N_WS, Q_PW, Q_YW
from .parameter_set import VehicleParams
from .terms import CONTACT_STEP_FACTOR as CONTACT_STEP_FACTOR
from .terms import contact_step_limit as _contact_step_limit
from .terms import n_substeps


def contact_step_limit(fr: FrameTerms, params: VehicleParams) -> float:
    """Largest sub-step for the stiffness the contact derivatives add (V-22) [s]
    (:func:`terms.contact_step_limit` of the held frame terms)."""
    none = np.zeros(N_POS)
    j_in = none if fr.j_in is None else fr.j_in
    j_pos = none if fr.j_pos is None else fr.j_pos
    j_spin = none[0:N_WS] if fr.j_spin is None else fr.j_spin
    return _contact_step_limit(j_spin, j_in[Q_YW], j_in[Q_PW], j_pos[Q_YW],
                               structure(params).pv)


def _rk4_step(f: Callable[[np.ndarray], np.ndarray], y: np.ndarray, h: float) -> np.ndarray:
    """One classical RK4 step of the autonomous ``ydot = f(y)`` (inputs held)."""
    k1 = f(y)
    k2 = f(y + 0.5 * h * k1)
    k3 = f(y + 0.5 * h * k2)
    k4 = f(y + h * k3)
    return y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_advance(
    x: np.ndarray,
    t0: float,
    h: float,
    h_sub: float,
    inputs: VehicleInputs,
    params: VehicleParams,
    *,
    check: bool = True,
) -> np.ndarray:
    """Advance the state over ``[t0, t0+h]`` with classical RK4 sub-steps (V-22).

    Parameters
    ----------
    x : state at t0 (not modified)
    t0 : start time [s]; h : communication step [s]; h_sub : largest sub-step [s]
    inputs : held inputs; params : parameter set
    check : test the state bounds after every sub-step

    Returns
    -------
    state at t0 + h
    """
    return rk4_advance_prepared(x, t0, h, h_sub, frame_terms(inputs, params), params,
                                check=check)


def rk4_advance_prepared(
    x: np.ndarray,
    t0: float,
    h: float,
    h_sub: float,
    fr: FrameTerms,
    params: VehicleParams,
    *,
    check: bool = True,
) -> np.ndarray:
    """:func:`rk4_advance` with the input-only terms precomputed (``frame_terms``).

    With linear element laws the derivative is the step's affine form (V-24,
    :mod:`affine`) and a sub-step whose damper regimes are the same at both
    ends is the RK4 map of the frozen regime (V-25); a sub-step across a regime
    boundary is redone with the clipped RK4 stages. With hardening springs the
    element rows are evaluated at every stage.
    """
    n = n_substeps(h, min(h_sub, contact_step_limit(fr, params)))
    hh = h / n
    y = np.array(x, dtype=float)
    if structure(params).hardening:
        def f(y: np.ndarray) -> np.ndarray:
            return derivatives_prepared(y, fr, params)
        for k in range(n):
            y = _rk4_step(f, y, hh)
            if check:
                check_state(t0 + (k + 1) * hh, y)
        return y
    aff = affine_step(fr, params)
    maps: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
    regime = aff.regime(y)
    for k in range(n):
        # (V-25) the frozen-regime map, kept when the regime holds at the end
        if regime not in maps:
            maps[regime] = aff.rk4_map(regime, hh)
        P, q = maps[regime]
        y_new = P @ y + q
        end = aff.regime(y_new)
        if end != regime:  # across a regime boundary: the clipped stages
            y_new = _rk4_step(aff.derivative, y, hh)
            end = aff.regime(y_new)
        y, regime = y_new, end
        if check:
            check_state(t0 + (k + 1) * hh, y)
    return y
