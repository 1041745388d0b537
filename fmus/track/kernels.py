"""Compiled per-step kernels of Track.fmu and TrackIrregular.fmu (model.md §1.1, §1.3).

The formulas are not restated here: the kernels loop over the stations calling the
``jitable`` functions the numpy path calls with arrays (``common/jit.py``):
:func:`~.geometry.station_geometry` (T-4 ... T-6) and the irregular rails'
formulas of :mod:`irregularity_terms` (T-11 ... T-15). One call writes every output
of a step straight into the slave's output block.

numba keys a kernel's on-disk cache on this file alone: after editing a module it
calls in a source tree, delete ``__pycache__/kernels*.nb*`` (a built FMU compiles anew).
"""

from __future__ import annotations

from collections.abc import Callable

from ..common.jit import njit
from .geometry import station_geometry
from .irregularity import AlignmentGauge, Irregularity, TwoRails
from .irregularity_terms import (
    alignment_gauge_rails,
    cosine_table,
    run_in_window,
    spline_value,
    windowed_rails,
)


@njit
def track_outputs(s, shape, rails, out):
    """The Track outputs at the stations ``s`` [m] into ``out``: ``kappa``,
    ``dkappa_ds``, ``phi_se``, ``dphi_se_ds`` (``len(s)`` each, T-6), then ``rails``
    (the rails' stiffness and damping, constant).

    ``shape``: :attr:`~.geometry.TrackLayout.shape_parameters`.
    """
    n = s.shape[0]
    for i in range(n):
        out[i], out[n + i], out[2 * n + i], out[3 * n + i] = station_geometry(
            s[i], shape[0], shape[1], shape[2], shape[3], shape[4], shape[5], shape[6])
    for j in range(rails.shape[0]):
        out[4 * n + j] = rails[j]


@njit
def _write_rails(i, n, s_dot, y_l, y_r, d_l, d_r, out):
    """Station ``i`` of the irregular rails' outputs (T-14, T-15): ``y_irr_L``, ``y_irr_R``,
    then their rates ``d y/ds * s_dot`` (``n`` each)."""
    out[i], out[n + i] = y_l, y_r
    out[2 * n + i], out[3 * n + i] = d_l * s_dot, d_r * s_dot


@njit
def psd_rails(s, s_dot, run_in_length, fade_length, scale, a_omega0, a_period, a_ds, a_m, a_b,
              a_db, has_gauge, g_omega0, g_period, g_ds, g_m, g_b, g_db, out):
    """TrackIrregular's outputs at the first ``len(s_dot)`` stations of ``s`` for the FRA
    PSD source: alignment (and gauge, if ``has_gauge``) cosine sums from their tables
    (``CosineSum.table``), windowed and scaled (T-11 ... T-15)."""
    n = s_dot.shape[0]
    for i in range(n):
        w, dw = run_in_window(s[i], run_in_length, fade_length)
        a, da = cosine_table(s[i], a_omega0, a_period, a_ds, a_m, a_b, a_db)
        y_l, y_r, d_l, d_r = a, a, da, da
        if has_gauge:
            g, dg = cosine_table(s[i], g_omega0, g_period, g_ds, g_m, g_b, g_db)
            y_l, y_r, d_l, d_r = alignment_gauge_rails(a, da, g, dg)
        y_l, y_r, d_l, d_r = windowed_rails(w, dw, y_l, y_r, d_l, d_r, scale)
        _write_rails(i, n, s_dot[i], y_l, y_r, d_l, d_r, out)


@njit
def csv_rails(s, s_dot, run_in_length, fade_length, scale, l_x, l_y, l_h, l_m, r_x, r_y, r_h,
              r_m, out):
    """TrackIrregular's outputs for measured geometry: each rail's cubic spline
    (``CubicSpline``), windowed and scaled (T-13 ... T-15)."""
    n = s_dot.shape[0]
    for i in range(n):
        w, dw = run_in_window(s[i], run_in_length, fade_length)
        y_l, d_l = spline_value(s[i], l_x, l_y, l_h, l_m)
        y_r, d_r = spline_value(s[i], r_x, r_y, r_h, r_m)
        y_l, y_r, d_l, d_r = windowed_rails(w, dw, y_l, y_r, d_l, d_r, scale)
        _write_rails(i, n, s_dot[i], y_l, y_r, d_l, d_r, out)


def irregularity_call(irr: Irregularity) -> tuple[Callable[..., None], tuple] | None:
    """The kernel and its arguments after ``(s, s_dot)`` and before ``out`` that evaluate
    ``irr`` (None: a profile the kernels do not cover; the numpy path evaluates it)."""
    window = (irr.run_in.run_in_length, irr.run_in.fade_length, irr.scale)
    prof = irr.profile
    if isinstance(prof, AlignmentGauge) and prof.alignment.table is not None:
        gauge = prof.gauge
        if gauge is not None and gauge.table is None:
            return None
        g_table = prof.alignment.table if gauge is None else gauge.table
        return psd_rails, (*window, *prof.alignment.table, gauge is not None, *g_table)
    if isinstance(prof, TwoRails):
        sides = [(sp.x, sp.y, sp.h, sp.m) for sp in (prof.left, prof.right)]
        return csv_rails, (*window, *sides[0], *sides[1])
    return None
