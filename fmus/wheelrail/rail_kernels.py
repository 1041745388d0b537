"""Compiled glue of WheelRail.fmu: rails, contact and outputs in one call per update (§1.2, §2.5).

With the compiled contact (``contact_kernels.contact_kernel``), what the slave
did around it in Python cost more than the contact itself: the rail positions,
the Newton-secant solve of the rail velocities (T-17), the kinematics gather, the
output writes, and after each step the held-force rail step (T-8) and the next
solve's first guess. Here they are two kernels on the slave's flat value arrays:

* :func:`evaluate_outputs`: rail positions (T-14), the rail-velocity solve with the
  contact evaluated at every iterate, and every output written (the contact block,
  the ``*_eval`` echo, rail velocities, ``mode`` and ``derail``);
* :func:`advance_rails`: the committed modes, the rail step (T-8) and the warm start.

The formulas are the ``jitable`` ones of ``rails`` (:func:`rail_relax`,
:func:`rail_velocity`, :func:`rail_residual`, :func:`newton_correction`,
:func:`secant_slope`); the iteration of :func:`~.rails.solve_rail_velocity`
is written twice (masks there, loops here), as the contact procedure is, and
``tests/unit/test_wheelrail_rail_kernels.py`` ties the slave's two paths output
for output. Any input the fast tests refuse returns a status instead, and the
slave takes its Python path, which names the variable (same messages).

numba keys a kernel's on-disk cache on this file alone: after editing a module it
calls in a source tree, delete ``__pycache__/rail_kernels*.nb*``.
"""

from __future__ import annotations

import numpy as np

from ..common.jit import njit
from .contact_kernels import OUT_ROW, contact_kernel
from .rails import (
    newton_correction,
    rail_relax,
    rail_residual,
    rail_velocity,
    secant_slope,
)

#: :func:`evaluate_outputs` statuses; on the last two nothing is written that the Python
#: path would not write again (the slave takes it and names the problem)
CONVERGED, NOT_CONVERGED = 0, 1
BAD_RAIL = 2  #: a rail stiffness or damping not > 0
BAD_INPUT = 3  #: the contact kernel's fast input test failed
#: the contact kernel's output row of F_rail_L (F_rail_R follows)
F_RAIL_ROW = OUT_ROW["F_rail_L"]
#: positions in the ``pos`` array of :func:`evaluate_outputs` (flat Real, then Integer)
(P_RAIL_OUT, P_IRR, P_KC, P_OUT, P_ECHO, P_MODE, P_DERAIL) = range(7)
#: rows of the work array: the solved rail velocities, their slopes, the rail forces
W_V, W_SLOPE, W_F = range(3)


@njit
def _contact(flat, kin_idx, v, pos, kin, ty, coef, on_tread, on_flange, has_onset, yfc, yfc0,
             mu, law, max_iter, tol, modes_prev, out, modes, derail, oor, F):
    """The contact with the elastic rail velocities ``v`` (the rail velocity outputs
    written as ``v + v_irr``, T-15), and the force of each wheel on its rail into ``F``
    ([L1..L4, R1..R4]); returns the contact kernel's status (< 0: input refused)."""
    m = v.shape[0]
    n = m // 2
    p_v, p_virr = pos[P_RAIL_OUT] + m, pos[P_IRR] + m
    for j in range(m):
        flat[p_v + j] = v[j] + flat[p_virr + j]
    for r in range(kin_idx.shape[0]):
        for k in range(n):
            kin[r, k] = flat[kin_idx[r, k]]
    it = contact_kernel(ty, coef, on_tread, on_flange, has_onset, yfc, yfc0, mu, law, max_iter,
                        tol, kin, False, modes_prev, out, modes, derail, oor)
    for k in range(n):
        F[k] = out[F_RAIL_ROW, k]
        F[n + k] = out[F_RAIL_ROW + 1, k]
    return it


@njit
def evaluate_outputs(flat, flat_int, kin_idx, pos, out_rows, echo_src, y_el, v0, slope0,
                     modes_prev, oor_prev, ty, coef, on_tread, on_flange, has_onset, yfc, yfc0,
                     mu, law, max_iter, tol, atol, max_iterations, kin, out, modes, derail,
                     oor, work):
    """Rails and contact at the current inputs and rail state, every output written.

    ``flat``/``flat_int``: the slave's Real and Integer value arrays; ``kin_idx``: the
    flat positions of the contact kernel's kinematics rows; ``pos``: the first flat
    position of each block (``P_*``); ``out_rows``: the contact kernel's output rows of
    the contiguous contact output block; ``echo_src``: the inputs echoed as ``*_eval``.
    ``y_el``, ``v0``, ``slope0``: the elastic rail displacements, the first guess and
    its slopes (T-17). Writes the solution into ``work`` (``W_*`` rows) and the contact
    result into ``out``/``modes``/``derail``/``oor`` (``contact_kernels``).

    Returns ``(status, iterations, new_oor)``: ``CONVERGED``, ``NOT_CONVERGED`` (the
    last iterate is used), ``BAD_RAIL`` or ``BAD_INPUT``; the Newton-secant corrections
    made; whether a wheelset is out of the table that was not before (``oor_prev``).
    """
    m = y_el.shape[0]
    n = m // 2
    p_y, p_irr, p_kc = pos[P_RAIL_OUT], pos[P_IRR], pos[P_KC]
    for j in range(m):  # (T-14) the rails' positions, this FMU's outputs
        flat[p_y + j] = y_el[j] + flat[p_irr + j]
    for j in range(m):  # (T-7) a massless rail needs stiffness and damping
        if not (flat[p_kc + j] > 0.0 and flat[p_kc + m + j] > 0.0):
            return BAD_RAIL, 0, False
    k_r, c_r = flat[p_kc:p_kc + m], flat[p_kc + m:p_kc + 2 * m]
    v, slope, F = work[W_V], work[W_SLOPE], work[W_F]
    F_new = np.empty(m)
    g = np.empty(m)
    err = np.empty(m)
    dv = np.empty(m)
    v_try = np.empty(m)
    for j in range(m):
        slope[j] = min(slope0[j], 0.0)
        v_try[j] = v0[j]
        dv[j] = 0.0
    # (T-17) solve_rail_velocity, rail by rail; one contact call site (the first pass is
    # the evaluation at v0), so the contact kernel is compiled into this one once
    iterations = 0
    status = CONVERGED
    first = True
    while True:
        if _contact(flat, kin_idx, v_try, pos, kin, ty, coef, on_tread, on_flange, has_onset,
                    yfc, yfc0, mu, law, max_iter, tol, modes_prev, out, modes, derail, oor,
                    F_new) < 0:
            return BAD_INPUT, iterations, False
        worst = 0.0
        for j in range(m):
            if dv[j] != 0.0:
                slope[j] = secant_slope(F_new[j], F[j], dv[j])
            v[j], F[j] = v_try[j], F_new[j]
            g[j] = rail_residual(v[j], y_el[j], k_r[j], c_r[j], F[j])
            err[j] = abs(g[j]) / c_r[j]
            worst = max(worst, err[j])
        if not first:
            iterations += 1
        first = False
        if not worst > atol:
            break
        if iterations == max_iterations:
            status = NOT_CONVERGED
            break
        for j in range(m):
            dv[j] = 0.0 if err[j] <= atol else newton_correction(g[j], c_r[j], slope[j])
            v_try[j] = v[j] + dv[j]
    p_out = pos[P_OUT]
    for i in range(out_rows.shape[0]):  # the contact outputs: one contiguous block
        for k in range(n):
            flat[p_out + i * n + k] = out[out_rows[i], k]
    p_echo = pos[P_ECHO]
    for i in range(echo_src.shape[0]):  # (V-19) the state the outputs belong to
        flat[p_echo + i] = flat[echo_src[i]]
    new_oor = False
    for k in range(n):
        flat_int[pos[P_MODE] + k] = modes[k]
        flat_int[pos[P_DERAIL] + k] = derail[k]
        new_oor = new_oor or (oor[k] and not oor_prev[k])
    return status, iterations, new_oor


@njit
def advance_rails(flat, p_kc, modes_eval, oor_eval, work, t, h, decay, decay_key, check,
                  modes, oor, y_el, v_hist, t_hist, v_guess, slope_guess):
    """After an evaluation at ``t`` (``work``, ``modes_eval``, ``oor_eval``): commit the
    modes and out-of-range flags, step the rails over ``h`` with the force held (T-8),
    and set the next solve's first guess: the last two solutions extrapolated in time,
    or, before there are two, the held force's rail velocity at ``t + h`` (T-7).

    ``decay``: each rail's ``exp(-k h / c)``, formed by numpy
    (``rails.rail_decay``) at ``decay_key`` = ``[h, k..., c...]``. With
    ``check``, returns False and changes nothing unless that key is this step's (the
    caller then forms ``decay`` and calls again without ``check``); else True.
    """
    m = y_el.shape[0]
    if check:
        if decay_key[0] != h:
            return False
        for j in range(2 * m):
            if decay_key[1 + j] != flat[p_kc + j]:
                return False
    for k in range(modes.shape[0]):
        modes[k] = modes_eval[k]
        oor[k] = oor_eval[k]
    v, F = work[W_V], work[W_F]
    for j in range(m):
        y_el[j] = rail_relax(y_el[j], F[j], flat[p_kc + j], decay[j])
        v_hist[0, j] = v_hist[1, j]
        v_hist[1, j] = v[j]
        slope_guess[j] = work[W_SLOPE, j]
    t_hist[0] = t_hist[1]
    t_hist[1] = t
    t0, t1 = t_hist[0], t_hist[1]
    if t1 > t0:  # False while either is nan
        ratio = h / (t1 - t0)
        for j in range(m):
            v_guess[j] = v[j] + (v[j] - v_hist[0, j]) * ratio
    else:
        for j in range(m):
            v_guess[j] = rail_velocity(y_el[j], F[j], flat[p_kc + j], flat[p_kc + m + j])
    return True

