"""Kalker's linear creep coefficients (Table E.3, Kalker 1990; model.md C-14..C-16).

Numpy only (bundled into WheelRail.fmu). Interpolation (documented choice):
monotone piecewise-cubic Hermite (Fritsch-Carlson, "PCHIP") in the table
variable ``g`` within each case, which returns every node exactly and keeps each
coefficient monotone between nodes; then linear in Poisson's ratio between the
two bracketing columns (0, 0.25, 0.5). ``g`` outside [0.1, 1] is clipped to the
table (reported through the ``clipped`` flag).
"""

from __future__ import annotations

import numpy as np

G_NODES = np.round(np.arange(1, 11) * 0.1, 10)
NU_NODES = np.array([0.0, 0.25, 0.5])

# Case a <= b, g = a/b (a: semi-axis in the rolling direction). Rows g = 0.1..1.0,
# columns nu = 0, 0.25, 0.5. C11, C22, C23 as docs/model.md §A.11; C33 from Kalker's
# full Table E.3 (same source; see docs/model.md §2.3 on its verification).
C11_A = np.array([[2.51, 3.31, 4.85], [2.59, 3.37, 4.81], [2.68, 3.44, 4.80],
                  [2.78, 3.53, 4.82], [2.88, 3.62, 4.83], [2.98, 3.72, 4.91],
                  [3.09, 3.81, 4.97], [3.19, 3.91, 5.05], [3.29, 4.01, 5.12],
                  [3.40, 4.12, 5.20]])
C22_A = np.array([[2.51, 2.52, 2.53], [2.59, 2.63, 2.66], [2.68, 2.75, 2.81],
                  [2.78, 2.88, 2.98], [2.88, 3.01, 3.14], [2.98, 3.14, 3.31],
                  [3.09, 3.28, 3.48], [3.19, 3.41, 3.65], [3.29, 3.54, 3.82],
                  [3.40, 3.67, 3.98]])
C23_A = np.array([[0.334, 0.473, 0.731], [0.483, 0.603, 0.809], [0.607, 0.715, 0.889],
                  [0.720, 0.823, 0.977], [0.827, 0.929, 1.07], [0.930, 1.03, 1.18],
                  [1.03, 1.14, 1.29], [1.13, 1.25, 1.40], [1.23, 1.36, 1.51],
                  [1.33, 1.47, 1.63]])
C33_A = np.array([[6.42, 8.28, 11.7], [3.46, 4.27, 5.66], [2.49, 2.96, 3.72],
                  [2.02, 2.32, 2.77], [1.74, 1.93, 2.22], [1.56, 1.68, 1.86],
                  [1.43, 1.50, 1.60], [1.34, 1.37, 1.42], [1.27, 1.27, 1.27],
                  [1.21, 1.19, 1.16]])
# Case a > b, g = b/a; rows g = 0.1..1.0.
C11_B = np.array([[10.7, 11.7, 12.9], [6.96, 7.78, 8.82], [5.57, 6.34, 7.34],
                  [4.84, 5.57, 6.57], [4.37, 5.10, 6.11], [4.06, 4.78, 5.80],
                  [3.82, 4.54, 5.58], [3.65, 4.36, 5.42], [3.51, 4.22, 5.30],
                  [3.40, 4.12, 5.20]])
C22_B = np.array([[10.7, 12.8, 16.0], [6.96, 8.14, 9.79], [5.57, 6.40, 7.51],
                  [4.84, 5.48, 6.31], [4.37, 4.90, 5.56], [4.06, 4.50, 5.04],
                  [3.82, 4.21, 4.67], [3.65, 3.99, 4.39], [3.51, 3.81, 4.16],
                  [3.40, 3.67, 3.98]])
C23_B = np.array([[12.2, 14.6, 18.0], [5.72, 6.63, 7.89], [3.79, 4.32, 5.01],
                  [2.88, 3.24, 3.70], [2.35, 2.62, 2.96], [2.01, 2.23, 2.50],
                  [1.76, 1.95, 2.18], [1.58, 1.75, 1.94], [1.44, 1.59, 1.77],
                  [1.33, 1.47, 1.63]])
C33_B = np.array([[0.795, 0.526, 0.228], [0.828, 0.601, 0.341], [0.868, 0.674, 0.446],
                  [0.912, 0.747, 0.549], [0.958, 0.819, 0.650], [1.01, 0.892, 0.751],
                  [1.05, 0.965, 0.852], [1.10, 1.04, 0.954], [1.16, 1.11, 1.06],
                  [1.21, 1.19, 1.16]])

TABLES = {"a_le_b": (C11_A, C22_A, C23_A, C33_A), "a_gt_b": (C11_B, C22_B, C23_B, C33_B)}


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson monotone node slopes for data ``y`` (first axis) on nodes ``x``.

    ``y`` may have trailing axes (interpolated independently).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    h = np.diff(x)
    shape = (-1,) + (1,) * (y.ndim - 1)
    h_ = h.reshape(shape)
    d = np.diff(y, axis=0) / h_
    m = np.zeros_like(y)
    if len(x) == 2:
        m[:] = d[0]
        return m
    hk, hk1 = h_[1:], h_[:-1]
    w1 = 2.0 * hk + hk1
    w2 = hk + 2.0 * hk1
    d0, d1 = d[:-1], d[1:]
    same = (d0 * d1) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        hm = (w1 + w2) / (w1 / d0 + w2 / d1)
    m[1:-1] = np.where(same, hm, 0.0)
    # one-sided three-point ends, limited (as in Fritsch-Carlson / scipy PCHIP)
    for end, (hh0, hh1, dd0, dd1) in ((0, (h_[0], h_[1], d[0], d[1])),
                                      (-1, (h_[-1], h_[-2], d[-1], d[-2]))):
        me = ((2.0 * hh0 + hh1) * dd0 - hh0 * dd1) / (hh0 + hh1)
        me = np.where(np.sign(me) != np.sign(dd0), 0.0, me)
        me = np.where((np.sign(dd0) != np.sign(dd1)) & (np.abs(me) > 3 * np.abs(dd0)),
                      3.0 * dd0, me)
        m[end] = me
    return m


def hermite(x: np.ndarray, y: np.ndarray, m: np.ndarray, xq: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation at ``xq`` (clipped to the node range).

    ``y`` and ``m`` have the nodes on the first axis; the result has shape
    ``xq.shape + y.shape[1:]``.
    """
    x = np.asarray(x, dtype=float)
    xq = np.clip(np.asarray(xq, dtype=float), x[0], x[-1])
    i = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, len(x) - 2)
    h = x[i + 1] - x[i]
    t = (xq - x[i]) / h
    t2, t3 = t * t, t * t * t
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = t3 - 2 * t2 + t
    h01 = -2 * t3 + 3 * t2
    h11 = t3 - t2
    ex = (slice(None),) * xq.ndim + (None,) * (y.ndim - 1)
    return (h00[ex] * y[i] + (h10 * h)[ex] * m[i] + h01[ex] * y[i + 1]
            + (h11 * h)[ex] * m[i + 1])


_SLOPES = {case: tuple(pchip_slopes(G_NODES, t) for t in tabs) for case, tabs in TABLES.items()}


def kalker_coefficients(a_over_b, poisson: float = 0.28):
    """Kalker's C11, C22, C23, C33 for semi-axis ratio ``a/b`` (a rolling, b lateral).

    Returns ``(c11, c22, c23, c33, clipped)`` arrays shaped like ``a_over_b``;
    ``clipped`` marks ratios outside [0.1, 10] (evaluated at the table edge).
    """
    if not 0.0 <= poisson <= 0.5:
        raise ValueError(f"poisson = {poisson!r}; allowed [0, 0.5] (Table E.3 range)")
    q = np.asarray(a_over_b, dtype=float)
    clipped = (q < 0.1) | (q > 10.0)
    case_a = q <= 1.0
    g = np.where(case_a, q, 1.0 / q)
    g = np.clip(g, 0.1, 1.0)
    j = min(int(np.searchsorted(NU_NODES, poisson, side="right")) - 1, 1)
    w = (poisson - NU_NODES[j]) / (NU_NODES[j + 1] - NU_NODES[j])
    out = []
    for k in range(4):
        vals = {}
        for case in ("a_le_b", "a_gt_b"):
            tab = TABLES[case][k]
            sl = _SLOPES[case][k]
            v = hermite(G_NODES, tab, sl, g)  # shape g.shape + (3,)
            vals[case] = (1.0 - w) * v[..., j] + w * v[..., j + 1]
        out.append(np.where(case_a, vals["a_le_b"], vals["a_gt_b"]))
    return out[0], out[1], out[2], out[3], clipped
