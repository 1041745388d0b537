"""Compiled contact evaluation: :func:`evaluate_contact` as one numba kernel (model.md §2.5).

The numpy implementation in ``contact_procedure.py`` broadcasts over arrays
``(patch, side, wheelset)`` (it is the fallback without numba, ``common/jit.py``);
this kernel loops over their elements instead, because a contact evaluation is a
few hundred numpy calls on 16-element arrays whose cost is the call, not the data.
The formulas are not restated here: both paths call the same ``jitable`` functions
(with arrays there, scalars here), for the table interpolation (C-9,
``geometry_table``), creepages, Kalker's law and the cubic saturation
(C-17..C-22, ``creep``) or FASTSIM (C-21a..C-21c, ``fastsim``),
the normal-force fixed point of single- and two-point contact (C-26..C-29,
``normal_problem``, one convergence test over all wheels and patches), the
consistency procedure's margins and fallbacks (C-33), resultants and rate
derivatives (C-30..C-32, C-36, ``contact_procedure``), work and Nadal (C-34,
C-35, ``wear_indices``). What stays twice is the procedure around them (loops
here, masks there).

Its Python side (the table's arrays, the result, the FMU outputs' rows) is
``compiled_contact``. ``tests/unit/test_wheelrail_kernels.py`` compares every output with
:func:`~.contact_procedure.evaluate_contact` in every mode and fallback. numba keys
the kernel's on-disk cache on this file alone: after editing a module it calls in a
source tree, delete ``__pycache__/contact_kernels*.nb*`` (a built FMU compiles anew).
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from ..common.jit import njit
from .contact_procedure import (
    DERAIL_NADAL,
    DERAIL_OK,
    DERAIL_RANGE,
    MODE_SINGLE,
    MODE_TWO_LEFT,
    MODE_TWO_RIGHT,
    Kinematics,
    constrained_rail_force,
    creep_speed,
    entry_margin,
    fallback_excursions,
    patch_resultants,
    rate_terms,
)
from .creep import (
    absolute_yaw_rate,
    creepages,
    kalker_cubic,
    kalker_slopes,
    kalker_spin_ratio,
)
from .fastsim import patch_forces
from .geometry_table import (
    RUN_FIELDS,
    hermite_power,
    outside_table,
    table_interval,
)
from .hertz import contact_area
from .normal_problem import (
    CREEP_LAWS,
    N_FLOOR,
    SIDE_SIGN,
    normal_start,
    patch_balance,
    single_point_normal,
    two_point_determinant,
    two_point_normal,
)
from .wear_indices import contact_work, wheel_indices

#: rows of the kinematics array the kernel takes: the :class:`Kinematics` fields in order
KIN_FIELDS = tuple(f.name for f in fields(Kinematics))
#: per-patch result quantities, each 4 rows (L1, L2, R1, R2) of the output array
PATCH_QUANTITIES = ("N", "Fx", "Ft", "Mn", "xi_x", "xi_t", "phi", "work", "area")
#: per-wheelset result rows of the output array, after the per-patch block
WHEELSET_ROWS = ("Fy_ws", "Mz_ws", "Tspin_ws", "F_rail_L", "F_rail_R", "Y_L", "Y_R",
                 "LV_L", "LV_R", "nadal_L", "nadal_R", "delta_L", "delta_R", "r_L", "r_R",
                 "dFy_dvy", "dFy_dy", "dMz_ddpsi", "dTspin_domega", "W_L", "W_R",
                 "two_point_margin", "entry_margin_L", "entry_margin_R")
N_OUT = 4 * len(PATCH_QUANTITIES) + len(WHEELSET_ROWS)
#: the output array's row of each per-wheelset quantity
OUT_ROW = {name: 4 * len(PATCH_QUANTITIES) + k for k, name in enumerate(WHEELSET_ROWS)}
# the kernels' indices, named from the tuples above (a left/right pair: "_L" row, then +1)
(_I_V, _I_Y, _I_VY, _I_PSI, _I_DPSI, _I_OMEGA, _I_Q, _I_Y_RAIL, _I_V_RAIL, _I_K_RAIL,
 _I_C_RAIL, _I_KAPPA, _I_Y_IRR, _I_V_IRR) = (KIN_FIELDS.index(n) for n in (
    "V", "y", "vy", "psi", "dpsi", "omega", "Q_L", "y_rail_L", "v_rail_L", "k_rail_L",
    "c_rail_L", "kappa", "y_irr_L", "v_irr_L"))
# first row of each per-patch quantity (+ 2 side + patch: L1, L2, R1, R2)
(_O_N, _O_FX, _O_FT, _O_MN, _O_XI_X, _O_XI_T, _O_PHI, _O_WORK, _O_AREA) = (
    4 * PATCH_QUANTITIES.index(q) for q in PATCH_QUANTITIES)
(_O_FY, _O_MZ, _O_TSPIN, _O_F_RAIL, _O_Y, _O_LV, _O_NADAL, _O_DELTA, _O_R, _O_DFY_DVY,
 _O_DFY_DY, _O_DMZ_DDPSI, _O_DTSPIN_DOMEGA, _O_W, _O_TWO_POINT_MARGIN, _O_ENTRY_MARGIN) = (
    OUT_ROW[n] for n in ("Fy_ws", "Mz_ws", "Tspin_ws", "F_rail_L", "Y_L", "LV_L", "nadal_L",
                      "delta_L", "r_L", "dFy_dvy", "dFy_dy", "dMz_ddpsi", "dTspin_domega",
                      "W_L", "two_point_margin", "entry_margin_L"))
# the table fields (first axis of the geometry arrays)
_D, _R, _ARM, _CA, _CB, _K11, _K22, _K23, _K33 = (RUN_FIELDS.index(f) for f in (
    "delta", "r", "arm", "ca", "cb", "k11", "k22", "k23", "k33"))
_FASTSIM = CREEP_LAWS.index("fastsim")


@njit
def _table_point(y, coef, s, e, g, p, k):
    """Hermite interpolation (C-9) of side ``s`` at excursion ``e`` into ``g[:, p, s, k]``."""
    i, t = table_interval(y, e)
    for f in range(coef.shape[2]):
        g[f, p, s, k] = hermite_power(coef[i, s, f, 0], coef[i, s, f, 1], coef[i, s, f, 2],
                                      coef[i, s, f, 3], t)


@njit
def _creepages(g, cr, V, omega, edot, psi, yaw_abs):
    """Creepages of every patch (C-17..C-19) into ``cr[(x, t, phi), p, s, k]``."""
    for p in range(2):
        for s in range(2):
            for k in range(V.shape[0]):
                cr[0, p, s, k], cr[1, p, s, k], cr[2, p, s, k] = creepages(
                    V[k], omega[k], g[_R, p, s, k], g[_ARM, p, s, k], SIDE_SIGN[s],
                    g[_D, p, s, k], edot[s, k], psi[k], yaw_abs[k])


@njit
def _solve(Q, F_two, g, two, cr, mu, law, max_iter, tol, forces, n_raw):
    """Normal and creep forces (C-26..C-29): the numpy ``solve_normal_problem``, per element.

    ``law``: index into ``normal_problem.CREEP_LAWS``. Writes
    ``forces[(N, Fx, Ft, Mn), p, s, k]`` and the raw normal forces ``n_raw``; returns
    the iteration count (one convergence test over all elements).
    """
    n = Q.shape[1]
    N = np.empty((2, 2, n))
    rx = np.empty((2, 2, n))
    rm = np.empty((2, 2, n))
    rt = np.empty((2, 2, n))
    a1 = np.empty((2, 2, n))
    a2 = np.empty((2, 2, n))
    cd = np.empty((2, 2, n))            # cos d and s sin d of every patch
    ssd = np.empty((2, 2, n))
    for p in range(2):
        for s in range(2):
            for k in range(n):
                cd[p, s, k] = np.cos(g[_D, p, s, k])
                ssd[p, s, k] = SIDE_SIGN[s] * np.sin(g[_D, p, s, k])
    qmax = -np.inf
    for s in range(2):
        for k in range(n):
            n_tread, n_flange = normal_start(Q[s, k], cd[0, s, k], cd[1, s, k])
            N[0, s, k] = n_tread
            N[1, s, k] = n_flange if two[s, k] else 0.0
            qmax = max(qmax, Q[s, k])
    qmax = 1.0 + qmax
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007
        for p in range(2):
            for s in range(2):
                for k in range(n):
                    npk = max(N[p, s, k], N_FLOOR)
                    xi_x, xi_t, phi = cr[0, p, s, k], cr[1, p, s, k], cr[2, p, s, k]
                    if law == _FASTSIM and p == 1 and not two[s, k]:  # unloaded: no patch
                        rtk, rx[p, s, k], rm[p, s, k] = 0.0, 0.0, 0.0
                    elif law == _FASTSIM:                               # (C-21a..c)
                        fxf, ftf, mnf = patch_forces(
                            g[_CA, p, s, k], g[_CB, p, s, k], g[_K11, p, s, k],
                            g[_K22, p, s, k], g[_K23, p, s, k], npk, xi_x, xi_t, phi, mu)
                        rtk, rx[p, s, k], rm[p, s, k] = ftf / npk, fxf / npk, mnf / npk
                    else:                                               # (C-20..C-22)
                        sx, st, sp = kalker_slopes(g[_K11, p, s, k], g[_K22, p, s, k],
                                                   g[_K23, p, s, k], xi_x, xi_t, phi)
                        rx[p, s, k], rtk, scale, n23 = kalker_cubic(sx, st, sp, npk, mu)
                        rm[p, s, k] = kalker_spin_ratio(g[_K23, p, s, k], g[_K33, p, s, k],
                                                        xi_t, phi, npk, n23, scale)
                    a1[p, s, k], a2[p, s, k] = patch_balance(cd[p, s, k], ssd[p, s, k], rtk)
                    rt[p, s, k] = rtk
        change = 0.0
        for s in range(2):
            for k in range(n):
                if two[s, k]:
                    det = two_point_determinant(a1[0, s, k], a2[0, s, k], a1[1, s, k],
                                                a2[1, s, k])
                    n_tread, n_flange = two_point_normal(Q[s, k], F_two[s, k], a1[0, s, k],
                                                         a2[0, s, k], a1[1, s, k],
                                                         a2[1, s, k], det)
                else:
                    n_tread, n_flange = single_point_normal(Q[s, k], a1[0, s, k]), 0.0
                change = max(change, abs(n_tread - N[0, s, k]), abs(n_flange - N[1, s, k]))
                N[0, s, k], N[1, s, k] = n_tread, n_flange
        if change <= tol * qmax:
            break
    for p in range(2):
        for s in range(2):
            for k in range(n):
                nf = max(N[p, s, k], 0.0)
                n_raw[p, s, k] = N[p, s, k]
                forces[0, p, s, k] = nf
                forces[1, p, s, k] = rx[p, s, k] * nf
                forces[2, p, s, k] = rt[p, s, k] * nf
                forces[3, p, s, k] = rm[p, s, k] * nf
    return it


#: the kinematics rows ``Kinematics.check`` requires > 0 (loads) and >= 0 (speeds, rails)
_POSITIVE = tuple(KIN_FIELDS.index(n) for n in Kinematics.LOADS)
_NON_NEGATIVE = tuple(KIN_FIELDS.index(n) for n in Kinematics.FORWARD + Kinematics.RAIL_SUPPORT)


@njit
def _inputs_allowed(kin):
    """The fast test of ``Kinematics.check`` on the kinematics array: all finite, loads
    > 0, speeds and rail support >= 0 (False: ``Kinematics.check`` names the input)."""
    if not np.isfinite(kin.sum()):
        return False
    for k in range(kin.shape[1]):
        for i in _POSITIVE:
            if not kin[i, k] > 0.0:
                return False
        for i in _NON_NEGATIVE:
            if not kin[i, k] >= 0.0:
                return False
    return True


@njit
def contact_kernel(ty, coef, on_tread, on_flange, has_onset, yfc, yfc0, mu, law, max_iter,
                   tol, kin, checked, modes_prev, out, modes, derail, oor):
    """One contact evaluation of all wheelsets (model.md §2.5, C-26..C-36).

    ``kin``: ``(len(KIN_FIELDS), n)``; writes ``out`` ``(N_OUT, n)`` (rows: per-patch
    quantities L1, L2, R1, R2 of each of ``PATCH_QUANTITIES``, then ``WHEELSET_ROWS``),
    the final ``modes``, ``derail`` flags and out-of-range flags; returns the
    largest iteration count of the normal-force solves, or -1 (nothing evaluated)
    when ``kin`` fails the fast input test and ``checked`` is False.
    """
    if not checked and not _inputs_allowed(kin):
        return -1
    n = kin.shape[1]
    nf = coef.shape[2]
    V = np.empty(n)
    yaw_abs = np.empty(n)
    e = np.empty((2, n))
    edot = np.empty((2, n))
    Q = np.empty((2, n))
    F_two = np.empty((2, n))
    k_r = np.empty((2, n))
    c_r = np.empty((2, n))
    two = np.zeros((2, n), dtype=np.bool_)
    cand = np.empty(n, dtype=np.int64)
    g = np.empty((nf, 2, 2, n))
    cr = np.empty((3, 2, 2, n))
    forces = np.empty((4, 2, 2, n))
    n_raw = np.empty((2, 2, n))
    for k in range(n):
        V[k] = creep_speed(kin[_I_V, k])
        yaw_abs[k] = absolute_yaw_rate(kin[_I_DPSI, k], kin[_I_V, k], kin[_I_KAPPA, k])
        oor[k] = False
        for s in range(2):
            e[s, k] = kin[_I_Y, k] - kin[_I_Y_RAIL + s, k]
            edot[s, k] = kin[_I_VY, k] - kin[_I_V_RAIL + s, k]
            Q[s, k] = kin[_I_Q + s, k]
            k_r[s, k] = kin[_I_K_RAIL + s, k]
            c_r[s, k] = kin[_I_C_RAIL + s, k]
            if outside_table(ty, e[s, k]):
                oor[k] = True
            F_two[s, k] = constrained_rail_force(k_r[s, k], c_r[s, k], kin[_I_Y, k], yfc0[s],
                                                 kin[_I_Y_IRR + s, k], kin[_I_VY, k],
                                                 kin[_I_V_IRR + s, k])
        margin_L = entry_margin(e[0, k], yfc[0], SIDE_SIGN[0])
        margin_R = entry_margin(e[1, k], yfc[1], SIDE_SIGN[1])
        out[_O_ENTRY_MARGIN, k] = margin_L
        out[_O_ENTRY_MARGIN + 1, k] = margin_R
        mp = modes_prev[k]
        if mp == MODE_TWO_LEFT or mp == MODE_TWO_RIGHT:
            c = mp
        elif margin_L >= 0:
            c = MODE_TWO_LEFT
        elif margin_R >= 0:
            c = MODE_TWO_RIGHT
        else:
            c = MODE_SINGLE
        if (c == MODE_TWO_LEFT and not has_onset[0]) or (c == MODE_TWO_RIGHT
                                                         and not has_onset[1]):
            c = MODE_SINGLE
        cand[k] = c
        two[0, k] = c == MODE_TWO_LEFT
        two[1, k] = c == MODE_TWO_RIGHT
        for s in range(2):
            if two[s, k]:
                for f in range(nf):
                    g[f, 0, s, k] = on_tread[f, s]
            else:
                _table_point(ty, coef, s, e[s, k], g, 0, k)
            for f in range(nf):
                g[f, 1, s, k] = on_flange[f, s]
    _creepages(g, cr, V, kin[_I_OMEGA], edot, kin[_I_PSI], yaw_abs)
    iters = _solve(Q, F_two, g, two, cr, mu, law, max_iter, tol, forces, n_raw)
    any_failed = False
    failed = np.zeros((2, n), dtype=np.bool_)
    for k in range(n):
        nmin = np.inf
        for s in range(2):
            if two[s, k]:
                failed[s, k] = not (n_raw[0, s, k] > 0 and n_raw[1, s, k] > 0)
                any_failed = any_failed or failed[s, k]
                nmin = min(nmin, n_raw[0, s, k], n_raw[1, s, k])
        out[_O_TWO_POINT_MARGIN, k] = nmin
    if any_failed:
        # fall back to single-point: tread if the flange pulled, flange if the tread did
        g_fb = np.empty((nf, 2, 2, n))
        cr_fb = np.empty((3, 2, 2, n))
        f_fb = np.empty((4, 2, 2, n))
        raw_fb = np.empty((2, 2, n))
        for s in range(2):
            for k in range(n):
                e_tread, e_flange = fallback_excursions(e[s, k], yfc0[s], SIDE_SIGN[s])
                _table_point(ty, coef, s, e_tread if n_raw[1, s, k] <= 0 else e_flange,
                             g_fb, 0, k)
                for f in range(nf):
                    g_fb[f, 1, s, k] = g_fb[f, 0, s, k]
        _creepages(g_fb, cr_fb, V, kin[_I_OMEGA], edot, kin[_I_PSI], yaw_abs)
        no_two = np.zeros((2, n), dtype=np.bool_)
        it2 = _solve(Q, F_two, g_fb, no_two, cr_fb, mu, law, max_iter, tol, f_fb, raw_fb)
        iters = max(iters, it2)
        for s in range(2):
            for k in range(n):
                if failed[s, k]:
                    for p in range(2):
                        for q in range(4):
                            forces[q, p, s, k] = f_fb[q, p, s, k]
                        for q in range(3):
                            cr[q, p, s, k] = cr_fb[q, p, s, k]
                    for f in range(nf):
                        g[f, 0, s, k] = g_fb[f, 0, s, k]
        for k in range(n):
            if failed[0, k] or failed[1, k]:
                cand[k] = MODE_SINGLE
    _resultants(g, cr, forces, Q, cand, V, k_r, c_r, mu, oor, out, modes, derail)
    return iters


@njit
def _resultants(g, cr, forces, Q, cand, V, k_r, c_r, mu, oor, out, modes, derail):
    """Resultants, indices and rate derivatives (C-30..C-36) into ``out``."""
    n = Q.shape[1]
    for k in range(n):
        Fy = Mz = Ts = 0.0
        d_spin = d_yaw = d_lat = d_y = 0.0
        climb = False
        for s in range(2):
            two_s = cand[k] == (MODE_TWO_LEFT if s == 0 else MODE_TWO_RIGHT)
            fy_wheel = 0.0
            dmax = -np.inf                  # max over patches of (delta if loaded else 0)
            lat_wheel = 0.0
            for p in range(2):
                d = g[_D, p, s, k]
                N, Fx, Ft, Mn = (forces[0, p, s, k], forces[1, p, s, k], forces[2, p, s, k],
                                 forces[3, p, s, k])
                fy, mz, ts = patch_resultants(N, Fx, Ft, Mn, np.cos(d), np.sin(d),
                                              g[_R, p, s, k], g[_ARM, p, s, k], SIDE_SIGN[s])
                fy_wheel += fy
                Mz += mz
                Ts += ts
                active = N > 0
                xi_x = cr[0, p, s, k] if active else 0.0
                xi_t = cr[1, p, s, k] if active else 0.0
                phi = cr[2, p, s, k] if active else 0.0
                row = 2 * s + p                 # L1, L2, R1, R2
                out[_O_N + row, k] = N
                out[_O_FX + row, k] = Fx
                out[_O_FT + row, k] = Ft
                out[_O_MN + row, k] = Mn
                out[_O_XI_X + row, k] = xi_x
                out[_O_XI_T + row, k] = xi_t
                out[_O_PHI + row, k] = phi
                out[_O_WORK + row, k] = contact_work(Fx, Ft, xi_x, xi_t)
                out[_O_AREA + row, k] = contact_area(g[_CA, p, s, k], g[_CB, p, s, k], N)
                dmax = max(dmax, d if active else 0.0)
                if active:                      # (an unloaded patch adds 0)
                    spin, yaw, lat = rate_terms(g[_K11, p, s, k], g[_K22, p, s, k],
                                                g[_K23, p, s, k], cr[0, p, s, k],
                                                cr[1, p, s, k], cr[2, p, s, k], N,
                                                g[_R, p, s, k], g[_ARM, p, s, k], V[k], mu)
                    d_spin += spin
                    d_yaw += yaw
                    lat_wheel += lat
            Fy += fy_wheel
            d_lat += -c_r[s, k] if two_s else -lat_wheel
            d_y += -k_r[s, k] if two_s else 0.0
            Y, LV, nad, climbing = wheel_indices(fy_wheel, SIDE_SIGN[s], Q[s, k], dmax, mu)
            climb = climb or climbing
            out[_O_F_RAIL + s, k] = -fy_wheel
            out[_O_Y + s, k] = Y
            out[_O_LV + s, k] = LV
            out[_O_NADAL + s, k] = nad
            out[_O_DELTA + s, k] = g[_D, 0, s, k]
            out[_O_R + s, k] = g[_R, 0, s, k]
            out[_O_W + s, k] = out[_O_WORK + 2 * s, k] + out[_O_WORK + 2 * s + 1, k]
        out[_O_FY, k], out[_O_MZ, k], out[_O_TSPIN, k] = Fy, Mz, Ts
        out[_O_DFY_DVY, k], out[_O_DFY_DY, k] = d_lat, d_y
        out[_O_DMZ_DDPSI, k], out[_O_DTSPIN_DOMEGA, k] = -d_yaw, -d_spin
        modes[k] = cand[k]
        derail[k] = DERAIL_RANGE if oor[k] else (DERAIL_NADAL if climb else DERAIL_OK)
