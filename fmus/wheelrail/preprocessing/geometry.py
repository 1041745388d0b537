"""Contact-geometry preprocessor: rigid profiles, minimum vertical distance (model.md §2.2).

For each lateral shift ``y`` of the wheelset relative to the (rigid, nominal)
track, find the roll ``phi`` and the vertical position at which both wheels
touch their rails with zero gap and no penetration (C-5..C-7); record the
contact point(s) of each wheel; detect a second point on the same wheel and
locate the two-point onset exactly (C-8); compute tread and equivalent conicity
and the flange clearance. Preprocessing only (scipy allowed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ...common.units import IN
from ..geometry_table import POINT_FIELDS, ContactTable, columns
from .profiles import Profile, ProfileError, wheel_back_offset

#: gap tolerance below which a second local minimum counts as a contact point [m]
CONTACT_TOL = 1.0e-6
#: offset of the row just past a two-point onset (the jump in the carrying point) [m]
ONSET_EPS = 1.0e-7
#: local minima closer than this on the wheel are one contact zone [m]
ZONE = 3.0e-3
#: a jump of the contact to a point steeper than this is a flange (two-point) onset [rad]
FLANGE_ANGLE = math.pi / 4
#: every jump, window edge and 45-degree crossing is located by bisection to this [m]
JUMP_TOL = 1.0e-10
#: how far from a jump the edges of its two-minima window are searched [m]
WINDOW_REACH = 5.0e-3


@dataclass(frozen=True)
class PairSetup:
    """A wheel/rail profile pair mounted as a wheelset on a track (SI).

    gauge : track gauge, measured ``gauge_depth`` below the rail top
    back_to_back : distance between the flange backs of the two wheels
    r0 : wheel radius at the wheel profile origin (z = 0)
    back_offset : flange back face to wheel-profile origin [m]; ``None``: the
        constructed profile's own ``flange_back_y`` (a file profile has none and
        must be given it: the placement is never inferred, model.md §2.2)
    """

    wheel: Profile
    rail: Profile
    gauge: float = 56.5 * IN
    gauge_depth: float = 0.625 * IN
    back_to_back: float = 53.375 * IN
    r0: float = 14.0 * IN
    back_offset: float | None = None

    def __post_init__(self) -> None:
        for nm in ("gauge", "gauge_depth", "back_to_back", "r0"):
            v = getattr(self, nm)
            if not (math.isfinite(v) and v > 0):
                raise ProfileError(f"pair setup: {nm} = {v!r} m; allowed > 0")
        if self.back_to_back >= self.gauge:
            raise ProfileError(f"pair setup: back_to_back = {self.back_to_back!r} m must be < "
                               f"gauge = {self.gauge!r} m")
        if self.back_offset is not None and not (math.isfinite(self.back_offset)
                                                 and 0 < self.back_offset < 0.2):
            raise ProfileError(f"pair setup: back_offset = {self.back_offset!r} m (flange back "
                               "to wheel-profile origin); allowed 0 < back_offset < 0.2 m")
        self.flange_back_offset  # noqa: B018 - a wheel without a known flange back fails here

    @property
    def flange_back_offset(self) -> float:
        """Distance from the flange back face to the wheel-profile origin [m]."""
        return wheel_back_offset(self.wheel) if self.back_offset is None else self.back_offset

    @property
    def wheel_origin(self) -> float:
        """Lateral distance Yw from the wheelset centre to each wheel-profile origin [m]."""
        return 0.5 * self.back_to_back + self.flange_back_offset

    def placement(self) -> dict[str, float | str]:
        """How the wheels are placed on the axle, for the table's metadata (model.md §2.2)."""
        return dict(back_to_back_m=self.back_to_back, flange_back_offset_m=self.flange_back_offset,
                    flange_back_source=("given" if self.back_offset is not None
                                        else "profile constructor (flange_back_y)"),
                    wheel_origin_m=self.wheel_origin)

    def rail_origin(self) -> tuple[float, float]:
        """(Yr, z_top): lateral position of each rail-profile origin [m], rail top height."""
        rp = self.rail
        ztop = float(np.max(rp.z))
        ktop = int(np.argmax(rp.z))
        target = ztop - self.gauge_depth
        yy, zz = rp.y[: ktop + 1], rp.z[: ktop + 1]
        below = np.nonzero(zz <= target)[0]
        if below.size == 0:
            reach = ztop - float(np.min(zz))
            raise GaugeDepthError(f"rail {rp.name!r}: gauge face does not reach "
                                  f"{self.gauge_depth:.4g} m below the top (it reaches "
                                  f"{reach:.4g} m); measure the gauge higher or extend the "
                                  "profile", reach)
        j = int(below[-1])
        yg = yy[j] + (target - zz[j]) * (yy[j + 1] - yy[j]) / (zz[j + 1] - zz[j])
        return 0.5 * self.gauge - yg, ztop


class GaugeDepthError(ProfileError):
    """The rail's gauge face ends above the depth where the gauge is measured;
    ``reach`` [m] is how far below the top the profile's gauge side does go."""

    def __init__(self, message: str, reach: float) -> None:
        super().__init__(message)
        self.reach = reach


class _Solver:
    """Gap evaluation for one pair (vectorised over wheel sample points)."""

    def __init__(self, setup: PairSetup, step: float = 5.0e-5) -> None:
        self.s = setup
        w = setup.wheel
        self.ws, self.wz = w.resampled(step)
        self.Yw = setup.wheel_origin
        self.Yr, self.ztop = setup.rail_origin()
        self.ry, self.rz = setup.rail.resampled(step / 2)
        self.r0 = setup.r0

    def gaps(self, y: float, phi: float, side: int) -> tuple[np.ndarray, np.ndarray]:
        """Vertical gap at every wheel sample (axle centre at height r0), and rail u."""
        Y = side * (self.Yw + self.ws)
        Z = -(self.r0 + self.wz)
        c, s = math.cos(phi), math.sin(phi)
        yt = y + Y * c - Z * s
        zt = self.r0 + Y * s + Z * c
        u = side * yt - self.Yr
        h = np.interp(u, self.ry, self.rz, left=np.nan, right=np.nan) - self.ztop
        g = zt - h
        return np.where(np.isfinite(g), g, np.inf), u

    def minima(self, y: float, phi: float, side: int) -> list[tuple[float, float]]:
        """Local gap minima ``(gap, s_wheel)`` refined by a parabola, lowest first, <= 2 zones."""
        g, _ = self.gaps(y, phi, side)
        inner = (g[1:-1] <= g[:-2]) & (g[1:-1] < g[2:]) & np.isfinite(g[1:-1])
        idx = np.nonzero(inner)[0] + 1
        if idx.size == 0:
            k = int(np.argmin(g))
            return [(float(g[k]), float(self.ws[k]))]
        order = idx[np.argsort(g[idx])]
        picked: list[int] = []
        for k in order:
            if all(abs(self.ws[k] - self.ws[p]) > ZONE for p in picked):
                picked.append(int(k))
            if len(picked) == 2:
                break
        out = []
        for k in picked:
            g0, g1, g2 = g[k - 1], g[k], g[k + 1]
            den = g0 - 2 * g1 + g2
            t = 0.5 * (g0 - g2) / den if den > 0 else 0.0
            t = max(-1.0, min(1.0, t))
            gm = g1 - 0.25 * (g0 - g2) * t
            sm = self.ws[k] + t * (self.ws[1] - self.ws[0])
            out.append((float(gm), float(sm)))
        out.sort()
        return out

    def roll(self, y: float) -> float:
        """Roll at which the two wheels' minimum gaps are equal (C-6)."""
        def f(phi: float) -> float:
            return self.minima(y, phi, 1)[0][0] - self.minima(y, phi, -1)[0][0]

        lo, hi = -0.08, 0.08
        flo, fhi = f(lo), f(hi)
        if not (np.isfinite(flo) and np.isfinite(fhi)) or flo * fhi > 0:
            raise ProfileError(
                f"contact geometry: no roll in [{lo}, {hi}] rad brings both wheels into contact "
                f"at y = {y * 1e3:.3f} mm (wheel {self.s.wheel.name!r}, rail {self.s.rail.name!r}"
                "): do the profiles touch? check gauge, back-to-back and profile orientation"
            )
        return brentq(f, lo, hi, xtol=1e-12, rtol=1e-12, maxiter=200)

    def point(self, y: float, phi: float, zc: float, side: int, s_w: float) -> dict[str, float]:
        """Contact quantities of the wheel point ``s_w`` (C-7)."""
        w, rail = self.s.wheel, self.s.rail
        Y = side * (self.Yw + s_w)
        dz = float(w.z_at(s_w))
        Z = -(self.r0 + dz)
        yt = y + Y * math.cos(phi) - Z * math.sin(phi)
        u = side * yt - self.Yr
        zt = self.r0 + Y * math.sin(phi) + Z * math.cos(phi) + zc
        gap = zt - (float(rail.z_at(u)) - self.ztop)
        return dict(contact_angle_rad=math.atan(float(rail.slope(u))),
                    rolling_radius_m=self.r0 + dz, rail_contact_y_m=u, wheel_contact_y_m=s_w,
                    arm_m=self.Yw + s_w, rail_curv_1pm=float(rail.convexity(u)),
                    wheel_curv_1pm=float(w.convexity(s_w)), gap_m=gap)

    def row(self, y: float) -> dict[str, float]:
        phi = self.roll(y)
        zc = -self.minima(y, phi, 1)[0][0]
        out: dict[str, float] = dict(y_m=y, roll_rad=phi, z_m=zc)
        for side, name in ((1, "left"), (-1, "right")):
            mins = self.minima(y, phi, side)
            pts = [self.point(y, phi, zc, side, sm) for _, sm in mins]
            for p in pts:
                p["gap_m"] = max(p["gap_m"], 0.0)
            in_contact = [p for p, (gm, _) in zip(pts, mins, strict=True)
                          if gm + zc <= CONTACT_TOL]
            if len(in_contact) == 2:
                tread, flange = sorted(in_contact, key=lambda p: -p["wheel_contact_y_m"])
                carrying = 1 if mins[0][1] == tread["wheel_contact_y_m"] else 2
                p1, p2, n = tread, flange, 2
            else:
                p1, n, carrying = pts[0], 1, 1
                p2 = None
            out[f"{name}_n_contacts"] = n
            out[f"{name}_carrying"] = carrying
            for f in POINT_FIELDS:
                out[f"{name}_{f}"] = p1[f]
                out[f"{name}2_{f}"] = p2[f] if p2 else math.nan
            out[f"_{name}_s"] = mins[0][1]  # for the jump search
        return out

    def carrying_s(self, y: float, side: int) -> float:
        """Wheel position of the load-carrying (lowest) gap minimum at shift ``y``."""
        return self.minima(y, self.roll(y), side)[0][1]

    def min_near(self, y: float, side: int, s_ref: float) -> float | None:
        """Wheel position of the gap minimum within one zone of ``s_ref``, or ``None``."""
        near = [m[1] for m in self.minima(y, self.roll(y), side) if abs(m[1] - s_ref) <= ZONE]
        return min(near, key=lambda sm: abs(sm - s_ref)) if near else None

    def carrying_angle(self, y: float, side: int) -> float:
        """Contact angle of the load-carrying point at shift ``y`` [rad]."""
        phi = self.roll(y)
        zc = -self.minima(y, phi, 1)[0][0]
        return self.point(y, phi, zc, side, self.minima(y, phi, side)[0][1])["contact_angle_rad"]


def _bisect_jump(sol: _Solver, side: int, ya: float, sa: float, yb: float, sb: float
                 ) -> tuple[float, float, float, float]:
    """Bracket ``[ya, yb]`` of width <= ``JUMP_TOL`` where the carrying point leaves zone ``sa``.

    ``sa``/``sb``: the carrying wheel positions at ``ya``/``yb``; they are tracked to
    the bracket ends, so the two points of the jump are the returned ``sa``, ``sb``.
    """
    while abs(yb - ya) > JUMP_TOL:
        ym = 0.5 * (ya + yb)
        sm = sol.carrying_s(ym, side)
        if abs(sm - sa) <= abs(sm - sb):
            ya, sa = ym, sm
        else:
            yb, sb = ym, sm
    return ya, sa, yb, sb


def _window_edge(sol: _Solver, side: int, y0: float, s0: float, direction: int,
                 step: float, reach: float) -> float | None:
    """Shift where the gap minimum tracked from ``(y0, s0)`` stops existing (C-8).

    Walks by ``step`` in ``direction`` (+1: increasing ``y``) up to ``reach``, then
    bisects to ``JUMP_TOL``. ``None`` if the minimum still exists at ``reach``.
    """
    y_in, s_in = y0, s0
    y_out = None
    for _ in range(max(int(math.ceil(reach / step)), 1)):
        y_try = y_in + direction * step
        s_new = sol.min_near(y_try, side, s_in)
        if s_new is None:
            y_out = y_try
            break
        y_in, s_in = y_try, s_new
    if y_out is None:
        return None
    while abs(y_out - y_in) > JUMP_TOL:
        ym = 0.5 * (y_in + y_out)
        s_new = sol.min_near(ym, side, s_in)
        if s_new is None:
            y_out = ym
        else:
            y_in, s_in = ym, s_new
    return 0.5 * (y_in + y_out)


def _angle_crossing(sol: _Solver, side: int, ya: float, yb: float, angle: float) -> float:
    """Shift in ``[ya, yb]`` where the carrying contact angle reaches ``angle`` (bisection)."""
    while abs(yb - ya) > JUMP_TOL:
        ym = 0.5 * (ya + yb)
        if sol.carrying_angle(ym, side) > angle:
            yb = ym
        else:
            ya = ym
    return 0.5 * (ya + yb)


def _jump_rows(sol: _Solver, side: int, name: str, y_jump: float, s_tread: float,
               s_flange: float) -> tuple[dict, dict, dict, dict]:
    """The rows at a jump (both points touch) and ``ONSET_EPS`` past it; the two points."""
    r_on = sol.row(y_jump)
    phi, zc = r_on["roll_rad"], r_on["z_m"]
    tread, flange = sorted([sol.point(y_jump, phi, zc, side, s_tread),
                            sol.point(y_jump, phi, zc, side, s_flange)],
                           key=lambda p: -p["wheel_contact_y_m"])
    r_on[f"{name}_n_contacts"] = 2
    for f in POINT_FIELDS:  # at the jump both points touch: tread-side point main
        r_on[f"{name}_{f}"] = tread[f]
        r_on[f"{name}2_{f}"] = flange[f]
    r_on[f"{name}_carrying"] = 1
    r_on[f"{name}_gap_m"] = r_on[f"{name}2_gap_m"] = 0.0
    r_past = sol.row(y_jump + side * ONSET_EPS)
    if r_past[f"{name}_n_contacts"] == 2:
        r_past[f"{name}_carrying"] = 2
    return r_on, r_past, tread, flange


def build_table(setup: PairSetup, y_max: float = 0.012, step: float = 1.0e-4,
                amplitudes: tuple[float, ...] = (0.001, 0.002, 0.003, 0.004, 0.006)
                ) -> ContactTable:
    """Tabulate the contact geometry of ``setup`` for shifts in [-y_max, y_max] (C-5..C-9).

    Rows: a uniform grid of spacing ``step`` plus, per side and per jump of the
    carrying point between zones, a row at the jump (both points touching) and a
    row ``ONSET_EPS`` beyond it. Every jump is located by bisection between grid
    rows to ``JUMP_TOL`` whatever ``step`` (C-8), with the window of shifts in which
    both gap minima exist; the first jump to a point steeper than ``FLANGE_ANGLE``
    is the two-point onset. Without one, the shift where the contact angle reaches
    ``FLANGE_ANGLE`` is located the same way.
    """
    if not (0 < step <= 0.002 and 0 < y_max <= 0.05 and y_max > 10 * step):
        raise ProfileError(f"contact table grid: y_max = {y_max!r} m, step = {step!r} m; "
                           "allowed 0 < step <= 2 mm, 10*step < y_max <= 50 mm")
    sol = _Solver(setup)
    n = int(round(y_max / step))
    grid = np.linspace(-n * step, n * step, 2 * n + 1)
    rows = [sol.row(float(y)) for y in grid]
    onsets: dict[str, dict | None] = {}
    jumps: dict[str, list[float]] = {}
    windows: dict[str, list[dict]] = {}
    angle_reached: dict[str, float | None] = {}
    extra: list[dict] = []
    for side, name in ((1, "left"), (-1, "right")):
        onsets[name], jumps[name], windows[name], angle_reached[name] = None, [], [], None
        idx = range(n, 2 * n) if side == 1 else range(n, 0, -1)
        for k in idx:
            ya, sa = float(grid[k]), rows[k][f"_{name}_s"]
            y2, s2 = float(grid[k + side]), rows[k + side][f"_{name}_s"]
            while abs(sa - s2) > ZONE:  # one or more jumps between these rows
                ya, sa, yb, sb = _bisect_jump(sol, side, ya, sa, y2, s2)
                if abs(sa - sb) <= ZONE:  # fast but continuous: no jump
                    ya, sa = yb, sb
                    continue
                yo = 0.5 * (ya + yb)
                r_on, r_past, tread, flange = _jump_rows(sol, side, name, yo, sa, sb)
                extra += [r_on, r_past]
                lo = _window_edge(sol, side, yo, sb, -side, step, WINDOW_REACH)
                hi = _window_edge(sol, side, yo, sa, side, step, WINDOW_REACH)
                # ordered by y; None: the minimum still exists WINDOW_REACH away
                win = [lo, hi] if side == 1 else [hi, lo]
                kind = "flange" if flange["contact_angle_rad"] > FLANGE_ANGLE else "tread"
                windows[name].append(dict(y_m=yo, kind=kind, window_m=win))
                if kind == "flange":  # the two-point (tread + flange) onset
                    onsets[name] = dict(y_m=yo, window_m=win)
                    break
                jumps[name].append(yo)  # a tread jump: rigid discontinuity, no mode change
                ya, sa = yb, sb
            if onsets[name]:
                break
        if onsets[name] is None:
            for k in idx:
                if rows[k + side][f"{name}_contact_angle_rad"] > FLANGE_ANGLE >= \
                        rows[k][f"{name}_contact_angle_rad"]:
                    angle_reached[name] = _angle_crossing(sol, side, float(grid[k]),
                                                          float(grid[k + side]), FLANGE_ANGLE)
                    break
    allrows = sorted(rows + extra, key=lambda r: r["y_m"])
    # remove grid rows closer than ONSET_EPS to an inserted row (keep the inserted)
    keep = []
    for r in allrows:
        if keep and abs(r["y_m"] - keep[-1]["y_m"]) < 0.5 * ONSET_EPS:
            if r in extra:
                keep[-1] = r
            continue
        keep.append(r)
    data = {c: np.array([r[c] for r in keep], dtype=float) for c in columns()}
    table = ContactTable(data, {})
    meta = dict(
        wheel=setup.wheel.name, wheel_source=setup.wheel.source,
        rail=setup.rail.name, rail_source=setup.rail.source,
        gauge_m=setup.gauge, gauge_depth_m=setup.gauge_depth, r0_m=setup.r0,
        **setup.placement(), rail_origin_m=sol.Yr, y_max_m=float(grid[-1]), step_m=step,
        contact_tol_m=CONTACT_TOL, jump_tol_m=JUMP_TOL, onsets=onsets,
        tread_jumps_m=jumps, jump_windows_m=windows, flange_angle_reached_m=angle_reached,
    )
    table.meta = meta
    meta["centred_rolling_radius_m"] = float(np.interp(0.0, data["y_m"],
                                                       data["left_rolling_radius_m"]))
    meta["tread_conicity"] = tread_conicity(table)
    meta["equivalent_conicity"] = {f"{a:.4f}": equivalent_conicity(table, a)
                                   for a in amplitudes if a <= table.y[-1]}
    meta["flange_clearance_m"] = flange_clearance(table)
    return table


def carrying(table: ContactTable, side: str, field: str) -> np.ndarray:
    """Column ``field`` of the load-carrying point of ``side`` for every row."""
    d = table.data
    return np.where(d[f"{side}_carrying"] == 2, d[f"{side}2_{field}"], d[f"{side}_{field}"])


def rolling_radius_difference(table: ContactTable) -> np.ndarray:
    """``r_left - r_right`` [m] per row (C-23)."""
    return (carrying(table, "left", "rolling_radius_m")
            - carrying(table, "right", "rolling_radius_m"))


#: Rows within this distance of the fit window's edge belong to it: a grid row at
#: ``y_fit`` is in whatever ``y_max`` the grid was built from (linspace rounding).
FIT_EDGE_TOL = 1.0e-9


def tread_conicity(table: ContactTable, y_fit: float = 0.002) -> float:
    """Least-squares slope of ``(r_L - r_R)/2`` over ``|y| <= y_fit`` (C-24).

    Independent of the table's ``y_max`` (any ``y_max >= y_fit``): the rows at
    ``+/- y_fit`` are included to :data:`FIT_EDGE_TOL` (model.md §2.2, "Conicity").
    """
    y = table.y
    m = np.abs(y) <= y_fit + FIT_EDGE_TOL
    dr = rolling_radius_difference(table)[m]
    return float(np.sum(y[m] * dr) / (2.0 * np.sum(y[m] ** 2)))


def equivalent_conicity(table: ContactTable, amplitude: float, n: int = 720) -> float:
    """Equivalent conicity for a harmonic excursion of ``amplitude`` [m] (C-25).

    First-harmonic (describing-function) linearisation of the rolling-radius
    difference: ``lambda_e = 1/(2 pi A) * int_0^2pi dr(A sin t) sin t dt``; equals
    ``lambda`` for a cone.
    """
    if not 0 < amplitude <= table.y[-1]:
        raise ValueError(f"amplitude = {amplitude!r} m; allowed (0, {table.y[-1]!r}]")
    t = (np.arange(n) + 0.5) * 2 * np.pi / n
    dr = np.interp(amplitude * np.sin(t), table.y, rolling_radius_difference(table))
    return float(np.sum(dr * np.sin(t)) * (2 * np.pi / n) / (2 * np.pi * amplitude))


def flange_clearance(table: ContactTable, angle: float = FLANGE_ANGLE
                     ) -> dict[str, float | None]:
    """Flange clearance per side [m]: the two-point onset, else where delta first > ``angle``.

    Both are located by bisection when the table is built (``onsets``,
    ``flange_angle_reached_m``); a table without them falls back to its first row
    beyond ``angle``.
    """
    out: dict[str, float | None] = {}
    for s, sgn in (("left", 1), ("right", -1)):
        ons = table.meta.get("onsets", {}).get(s)
        if ons:
            out[s] = abs(float(ons["y_m"]))
            continue
        reached = (table.meta.get("flange_angle_reached_m") or {}).get(s)
        if reached is not None and angle == FLANGE_ANGLE:
            out[s] = abs(float(reached))
            continue
        y = table.y
        d = carrying(table, s, "contact_angle_rad")
        m = (sgn * y >= 0) & (d > angle)
        out[s] = float(np.min(np.abs(y[m]))) if np.any(m) else None
    return out


def centred_pair(wheel: Profile, rail: Profile, r_centred: float = 14.0 * IN,
                 **setup_kw) -> PairSetup:
    """A setup whose wheel radius makes the centred rolling radius exactly ``r_centred``.

    The paper's profiles were "adjusted to a centred rolling radius of 14.0 in"
    (model.md §2.1): the centred contact on the wheel is found and the nominal
    radius set so that the rolling radius there is ``r_centred``.
    """
    s0 = PairSetup(wheel, rail, r0=r_centred, **setup_kw)
    sol = _Solver(s0)
    phi = sol.roll(0.0)
    s_c = sol.minima(0.0, phi, 1)[0][1]
    dz = float(wheel.z_at(s_c))
    return PairSetup(wheel, rail, r0=r_centred - dz, **setup_kw)
