"""Contact of a yawed wheelset: contact locus and patch reference point (model.md §2.2).

The run-time tables are for a wheelset without yaw (C-5..C-9). This module
computes, for one wheel of a wheelset shifted by ``y``, rolled by ``phi`` and
yawed by ``psi`` on the nominal rigid track, the **contact locus**: for every
lateral track position the minimum over the longitudinal position of the vertical
distance between the wheel surface and the rail (C-8a). From it:

* the **initial contact point**, the locus minimum;
* the **patch reference point** at a given approach ``pen`` (the wheel lowered
  by ``pen`` from first touch): the centre of the interpenetration region, each
  locus position weighted by the integral over ``x`` of the squared
  interpenetration, with the gap approximated as
  ``g(x, y) = g_lc(y) + (x - x_lc)^2 / (2 r_nom)`` (C-8b) -- the weighting the
  CONTACT program reports its contact reference location with.

Preprocessing and checks only (numpy/scipy); the FMU never imports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .geometry import PairSetup
from .profiles import ProfileError


@dataclass(frozen=True)
class Locus:
    """Contact locus of one wheel on a uniform grid of track lateral positions ``y_t``.

    ``gap`` vertical distance wheel - rail with the axle centre at height ``r0``
    [m]; ``x`` longitudinal track position of the locus point; ``s`` its wheel
    profile coordinate; ``u`` the rail profile coordinate; ``delta`` the contact
    angle of the rail there (C-7 sign).
    """

    side: int
    y_t: np.ndarray
    gap: np.ndarray
    x: np.ndarray
    s: np.ndarray
    u: np.ndarray
    delta: np.ndarray
    rail_z: np.ndarray


@dataclass(frozen=True)
class PatchReference:
    """A reference point of one contact patch (SI; profile coordinates, field side +)."""

    x_track: float
    y_track: float
    rail_y: float
    rail_z: float
    wheel_y: float
    delta: float
    approach: float


def _rot(phi: float, psi: float) -> np.ndarray:
    """Wheelset to track: yaw ``psi`` about +z after roll ``phi`` about +x (§0 frame)."""
    cf, sf, cp, sp = math.cos(phi), math.sin(phi), math.cos(psi), math.sin(psi)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    return rz @ rx


def locus(setup: PairSetup, side: int, y: float, phi: float, psi: float,
          ds: float = 5.0e-5, dy: float = 2.5e-5, x_reach: float = 0.045,
          n_theta: int = 401, s_range: tuple[float, float] | None = None) -> Locus:
    """Contact locus of wheel ``side`` (+1 left, -1 right) at shift, roll and yaw (C-8a).

    The wheel surface is sampled at profile step ``ds`` and at ``n_theta`` angles
    about the axle covering ``|x| <= x_reach``; each angle's profile curve is
    interpolated onto track positions of step ``dy``; the minimum over the angles
    is refined by a parabola. ``s_range``: only that part of the wheel profile
    (finer steps at the same cost; positions resolve to about ``ds``).
    """
    if side not in (1, -1):
        raise ValueError(f"side = {side!r}; allowed +1 (left), -1 (right)")
    w, rail = setup.wheel, setup.rail
    yr, ztop = setup.rail_origin()
    s_lo, s_hi = (w.y_min, w.y_max) if s_range is None else (max(s_range[0], w.y_min),
                                                             min(s_range[1], w.y_max))
    s = np.arange(s_lo, s_hi, ds)
    r = setup.r0 + w.z_at(s)
    theta = np.linspace(-1.0, 1.0, n_theta) * math.asin(x_reach / float(np.min(r)))
    body = np.stack([r[None, :] * np.sin(theta)[:, None],
                     np.broadcast_to(side * (setup.wheel_origin + s), (n_theta, s.size)),
                     -r[None, :] * np.cos(theta)[:, None]])           # (3, theta, s)
    p = np.tensordot(_rot(phi, psi), body, axes=1)
    xt, yt, zt = p[0], p[1] + y, p[2] + setup.r0
    u = side * yt - yr
    # beyond the rail's trimmed ends (C-1) there is no surface: infinite gap, and a locus
    # position whose minimum touches such a sample is dropped (not finite below)
    inside = (u > rail.y_min) & (u < rail.y_max)
    h = np.where(inside, rail.z_at(np.clip(u, rail.y_min, rail.y_max)) - ztop, -np.inf)
    with np.errstate(invalid="ignore"):
        return _reduce(rail, side, yr, ztop, s, xt, yt, zt - h, dy, n_theta)


def _reduce(rail, side: int, yr: float, ztop: float, s: np.ndarray, xt: np.ndarray,
            yt: np.ndarray, g: np.ndarray, dy: float, n_theta: int) -> Locus:
    """Minimum over the angles at uniform track positions, parabola-refined (C-8a)."""
    lo, hi = float(np.max(np.min(yt, axis=1))), float(np.min(np.max(yt, axis=1)))
    grid = np.arange(lo, hi, dy)
    gg = np.empty((n_theta, grid.size))
    xx, ss = np.empty_like(gg), np.empty_like(gg)
    for j in range(n_theta):
        order = np.argsort(yt[j])
        gg[j] = np.interp(grid, yt[j, order], g[j, order])
        xx[j] = np.interp(grid, yt[j, order], xt[j, order])
        ss[j] = np.interp(grid, yt[j, order], s[order])
    k = np.clip(np.argmin(gg, axis=0), 1, n_theta - 2)
    cols = np.arange(grid.size)
    g0, g1, g2 = gg[k - 1, cols], gg[k, cols], gg[k + 1, cols]
    den = g0 - 2.0 * g1 + g2
    t = np.clip(np.where(den > 0, 0.5 * (g0 - g2) / np.where(den > 0, den, 1.0), 0.0), -1, 1)
    gmin = g1 - 0.25 * (g0 - g2) * t

    def at(a: np.ndarray) -> np.ndarray:
        return a[k, cols] + t * np.where(t > 0, a[k + 1, cols] - a[k, cols],
                                         a[k, cols] - a[k - 1, cols])

    uu = side * grid - yr
    ok = np.isfinite(gmin) & (uu > rail.y_min) & (uu < rail.y_max)
    if not np.any(ok):
        raise ProfileError("yawed contact locus: wheel and rail do not overlap laterally")
    uu = uu[ok]
    return Locus(side=side, y_t=grid[ok], gap=gmin[ok], x=at(xx)[ok], s=at(ss)[ok], u=uu,
                 delta=np.arctan(rail.slope(uu)), rail_z=rail.z_at(uu) - ztop)


def initial_contact(lc: Locus, near_u: float | None = None, zone: float = 3.0e-3
                    ) -> PatchReference:
    """The locus minimum, refined by a parabola between grid positions: first touch.

    ``near_u``: the minimum within ``zone`` of that rail coordinate instead (one
    patch of a two-point contact).
    """
    gap = lc.gap if near_u is None else np.where(np.abs(lc.u - near_u) <= zone, lc.gap, np.inf)
    k = int(np.clip(np.argmin(gap), 1, lc.gap.size - 2))
    g0, g1, g2 = lc.gap[k - 1:k + 2]
    den = g0 - 2.0 * g1 + g2
    t = float(np.clip(0.5 * (g0 - g2) / den, -1.0, 1.0)) if den > 0 else 0.0
    j = k + 1 if t > 0 else k - 1

    def at(v: np.ndarray) -> float:
        return float(v[k] + abs(t) * (v[j] - v[k]))

    return PatchReference(at(lc.x), at(lc.y_t), at(lc.u), at(lc.rail_z), at(lc.s),
                          at(lc.delta), 0.0)


def weighted_reference(setup: PairSetup, lc: Locus, y: float, phi: float, psi: float,
                       pen: float, d_comb: float = 4.0e-3) -> PatchReference:
    """Patch reference point at approach ``pen`` [m] (C-8b).

    The interpenetration regions are the runs of the locus where
    ``g_lc < g_min + pen``; regions whose lateral extents are closer than
    ``d_comb`` form one patch with the region of the minimum (CONTACT's combined
    patch, its ``D_COMB``). Per locus position the weight is
    ``int (p - (x - x_lc)^2/(2 r0))^2 dx = (16/15) p^2 sqrt(2 r0 p)`` with
    ``p = g_min + pen - g_lc``. The reference is the weighted mean of the track
    position, the rail height and the rail contact angle; its wheel coordinate
    is that point seen from the (lowered) wheelset.
    """
    if not pen > 0:
        raise ValueError(f"approach pen = {pen!r} m; allowed > 0")
    k = int(np.argmin(lc.gap))
    p = np.maximum(lc.gap[k] + pen - lc.gap, 0.0)
    a, b = k, k
    while a > 0 and p[a - 1] > 0:
        a -= 1
    while b < p.size - 1 and p[b + 1] > 0:
        b += 1
    grow = True
    while grow:  # take in the regions within d_comb of the patch
        grow = False
        left = np.nonzero(p[:a] > 0)[0]
        if left.size and lc.y_t[a] - lc.y_t[left[-1]] <= d_comb:
            a, grow = int(left[-1]), True
            while a > 0 and p[a - 1] > 0:
                a -= 1
        right = np.nonzero(p[b + 1:] > 0)[0] + b + 1
        if right.size and lc.y_t[right[0]] - lc.y_t[b] <= d_comb:
            b, grow = int(right[0]), True
            while b < p.size - 1 and p[b + 1] > 0:
                b += 1
    wgt = p[a:b + 1] ** 2.5
    tot = float(np.sum(wgt))

    def mean(v: np.ndarray) -> float:
        return float(np.sum(v[a:b + 1] * wgt) / tot)

    xc, yc, zc = mean(lc.x), mean(lc.y_t), mean(lc.rail_z)
    centre = np.array([0.0, y, setup.r0 - (lc.gap[k] + pen)])
    q = _rot(phi, psi).T @ (np.array([xc, yc, zc]) - centre)
    return PatchReference(xc, yc, lc.side * yc - setup.rail_origin()[0], zc,
                          lc.side * float(q[1]) - setup.wheel_origin, mean(lc.delta), pen)
