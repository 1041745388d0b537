"""The per-station formulas of the irregular rails, the one form both paths run (model.md §1.3).

Plain Python and numpy that numba compiles (``common/jit.py`` ``jitable``): the
classes of :mod:`irregularity` call them with arrays (all wheelsets at once),
the kernels of :mod:`kernels` with the scalars of one station: the run-in window
(T-13), the cosine sums from their table (T-12), the measured geometry's cubic
spline, alignment and gauge to rails (T-11) and the window and scale (T-14).

numba keys the kernels' on-disk cache on ``kernels.py`` alone: after editing this
module in a source tree, delete ``fmus/track/__pycache__/kernels*.nb*``.
"""

from __future__ import annotations

import numpy as np

from ..common import jit
from ..common.jit import jitable
from .geometry import faired_ramp


@jitable
def run_in_window(s, run_in_length, fade_length):
    """The run-in window ``w(s)`` and ``dw/ds`` [1/m] of :class:`RunIn` (T-13), arrays or
    scalars ``s`` [m] (``jitable``)."""
    if fade_length == 0.0:
        w = (s >= run_in_length) * 1.0
        return w, w * 0.0
    f, fp = faired_ramp((s - run_in_length) / fade_length)
    return f, fp / fade_length


def as_index(x: np.ndarray) -> np.ndarray:
    """Whole numbers ``x`` (floats) as int64 indices: numpy's ``astype`` in Python,
    ``int(x)`` compiled (for the scalars the kernels pass)."""
    return x.astype(np.int64)


if jit.AVAILABLE:  # numba's implementation of as_index, for scalars
    from numba.extending import overload

    @overload(as_index, jit_options={"nogil": True})
    def _as_index_compiled(x):
        def scalar(x):
            return np.int64(x)
        return scalar


@jitable
def cosine_table(s, omega0, period, ds, m, b, db):
    """``a(s)`` and ``da/ds`` of a :class:`CosineSum` from its table (T-12): ``Re(e^{iΩ_0
    s} B(s))`` with ``B`` and ``dB/ds`` interpolated by cubic Hermite polynomials between
    the ``m`` nodes (spacing ``ds``) of one period. Arrays or scalars ``s`` [m]."""
    u = np.mod(s, period) / ds
    j = np.minimum(as_index(np.floor(u)), m - 1)
    t = u - j
    t2, t3 = t * t, t * t * t
    b0, b1, d0, d1 = b[j], b[j + 1], db[j], db[j + 1]
    bs = ((2 * t3 - 3 * t2 + 1) * b0 + (t3 - 2 * t2 + t) * ds * d0
          + (3 * t2 - 2 * t3) * b1 + (t3 - t2) * ds * d1)
    dbs = ((6 * t2 - 6 * t) / ds * (b0 - b1) + (3 * t2 - 4 * t + 1) * d0
           + (3 * t2 - 2 * t) * d1)
    rot = np.exp(1j * omega0 * s)
    return (rot * bs).real, (rot * (1j * omega0 * bs + dbs)).real


@jitable
def spline_value(s, x, y, h, m):
    """Value and slope of a natural cubic spline (:class:`CubicSpline`) at ``s``: the end
    values held outside ``[x_0, x_n]`` with slope 0. Arrays or scalars ``s``."""
    inside = (s >= x[0]) & (s <= x[-1])
    sc = np.minimum(np.maximum(s, x[0]), x[-1])
    i = np.minimum(np.maximum(np.searchsorted(x, sc, side="right") - 1, 0), x.size - 2)
    hi = h[i]
    a = (x[i + 1] - sc) / hi
    b = (sc - x[i]) / hi
    value = (a * y[i] + b * y[i + 1]
             + ((a**3 - a) * m[i] + (b**3 - b) * m[i + 1]) * hi**2 / 6.0)
    slope = ((y[i + 1] - y[i]) / hi
             + ((1.0 - 3.0 * a**2) * m[i] + (3.0 * b**2 - 1.0) * m[i + 1]) * hi / 6.0)
    return value, slope * inside


@jitable
def alignment_gauge_rails(a, da, g, dg):
    """Both rails from the centreline alignment ``a`` and the gauge variation ``g`` (T-11):
    ``(y_L, y_R, dy_L/ds, dy_R/ds) = (a + g/2, a - g/2, a' + g'/2, a' - g'/2)``."""
    return a + 0.5 * g, a - 0.5 * g, da + 0.5 * dg, da - 0.5 * dg


@jitable
def windowed_rails(w, dw, y_l, y_r, d_l, d_r, k):
    """The rails' displacements and slopes times the run-in window ``w`` and ``scale``
    ``k`` (T-13, T-14): ``k w y`` and ``k (w' y + w y')``."""
    return k * w * y_l, k * w * y_r, k * (dw * y_l + w * d_l), k * (dw * y_r + w * d_r)
