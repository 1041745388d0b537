"""Wheel and rail profiles: type, readers/writers, parametric constructors (model.md §2.1).

Profile coordinates (used by every function here, SI):

* ``y`` lateral, measured from the profile's own origin, positive toward the
  **field side** (outward, away from the track centre). The same convention for
  the left and the right wheel/rail, so a pair is mirror-symmetric by construction.
* ``z``: for a **rail**, the height of the running surface (up positive); for a
  **wheel**, the increment of the rolling radius over the nominal radius ``r0``
  (positive = larger radius = toward the rail). The flange is at ``y < 0``, the
  rail's gauge face at ``y < 0``.

Profiles are stored as single-valued functions ``z(y)`` on increasing ``y``
(the near-vertical faces that can never touch are trimmed, see
:func:`single_valued`), with a cubic spline giving slope and curvature.
This module is for preprocessing only (scipy allowed); the FMU run time never
imports it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline

from ...common.units import IN

Kind = Literal["wheel", "rail"]


class ProfileError(ValueError):
    """A profile that cannot be used: names the file and line, or the parameter."""


@dataclass(frozen=True, eq=False)
class Profile:
    """A wheel or rail profile as a single-valued function ``z(y)``.

    Parameters
    ----------
    name : label used in tables and plots
    kind : ``"wheel"`` or ``"rail"``
    y : lateral coordinates [m], strictly increasing, field side positive
    z : rail: surface height [m]; wheel: rolling-radius increment [m]
    source : where it came from (file path or constructor with its parameters)
    params : the construction parameters (SI), for documentation
    """

    name: str
    kind: Kind
    y: np.ndarray
    z: np.ndarray
    source: str = ""
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        y = np.asarray(self.y, dtype=float)
        z = np.asarray(self.z, dtype=float)
        if y.ndim != 1 or y.shape != z.shape or y.size < 4:
            raise ProfileError(f"profile {self.name!r}: need >= 4 (y, z) points of equal length")
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
            raise ProfileError(f"profile {self.name!r}: non-finite coordinates")
        bad = np.nonzero(np.diff(y) <= 0.0)[0]
        if bad.size:
            k = int(bad[0])
            raise ProfileError(
                f"profile {self.name!r}: lateral coordinate not strictly increasing at point "
                f"{k + 1} (y = {y[k]:.6g} m, next {y[k + 1]:.6g} m)"
            )
        if self.kind not in ("wheel", "rail"):
            raise ProfileError(f"profile {self.name!r}: kind {self.kind!r}; allowed wheel, rail")
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)

    # ------------------------------------------------------------------ interpolant
    @cached_property
    def spline(self) -> CubicSpline:
        """Interpolating cubic spline of ``z(y)`` (not-a-knot ends)."""
        return CubicSpline(self.y, self.z)

    @property
    def y_min(self) -> float:
        return float(self.y[0])

    @property
    def y_max(self) -> float:
        return float(self.y[-1])

    def z_at(self, y: np.ndarray | float) -> np.ndarray:
        """Profile height at ``y`` [m] (within the profile range)."""
        return self.spline(y)

    def slope(self, y: np.ndarray | float) -> np.ndarray:
        """dz/dy at ``y``."""
        return self.spline(y, 1)

    def convexity(self, y: np.ndarray | float) -> np.ndarray:
        """Curvature of the profile curve toward the mating body [1/m], convex positive.

        Rail: ``-z''/(1+z'^2)^1.5`` (a crowned head is convex, > 0). Wheel: the
        surface is ``-r(y)`` seen from the rail, so also ``-z''/(1+z'^2)^1.5``
        (a conical tread is 0, a hollow tread or a flange throat is concave, < 0).
        """
        d1 = self.spline(y, 1)
        d2 = self.spline(y, 2)
        return -d2 / (1.0 + d1 * d1) ** 1.5

    def resampled(self, step: float) -> tuple[np.ndarray, np.ndarray]:
        """Points on a uniform ``y`` grid of spacing ``step`` [m] (spline values)."""
        n = max(int(math.ceil((self.y_max - self.y_min) / step)), 4)
        yy = np.linspace(self.y_min, self.y_max, n + 1)
        return yy, self.spline(yy)


# ---------------------------------------------------------------------- contour builder
@dataclass
class Contour:
    """Tangent-continuous chain of straight lines and circular arcs (for constructors).

    The chain starts at ``(y, z)`` heading at angle ``theta`` (radians, measured
    from +y toward +z). ``line(length)`` and ``arc(radius, sweep)`` append
    segments; a positive ``sweep`` turns counter-clockwise.
    """

    y: float
    z: float
    theta: float
    step: float = 5.0e-5
    pts: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self.pts = [(self.y, self.z)]

    def line(self, length: float) -> Contour:
        if length < 0:
            raise ProfileError(f"contour line length {length!r} m; allowed >= 0")
        n = max(int(math.ceil(length / self.step)), 1)
        for k in range(1, n + 1):
            s = length * k / n
            self.pts.append((self.y + s * math.cos(self.theta), self.z + s * math.sin(self.theta)))
        self.y, self.z = self.pts[-1]
        return self

    def arc(self, radius: float, sweep: float) -> Contour:
        if radius <= 0:
            raise ProfileError(f"contour arc radius {radius!r} m; allowed > 0")
        sgn = 1.0 if sweep >= 0 else -1.0
        # centre is to the left of the heading for a CCW turn
        cy = self.y - sgn * radius * math.sin(self.theta)
        cz = self.z + sgn * radius * math.cos(self.theta)
        n = max(int(math.ceil(abs(sweep) * radius / self.step)), 2)
        a0 = self.theta - sgn * math.pi / 2.0
        for k in range(1, n + 1):
            a = a0 + sweep * k / n
            self.pts.append((cy + radius * math.cos(a), cz + radius * math.sin(a)))
        self.theta += sweep
        self.y, self.z = self.pts[-1]
        return self

    def array(self) -> np.ndarray:
        return np.asarray(self.pts, dtype=float)


def single_valued(points: np.ndarray, max_slope_deg: float = 85.0) -> tuple[np.ndarray, int, int]:
    """Contiguous single-valued part of an ordered contour (increasing y, |slope| bounded).

    Returns the trimmed points (increasing ``y``) and the index range kept in the
    input order. The kept part is the longest run of segments with ``dy > 0`` and
    ``|dz/dy| <= tan(max_slope_deg)``; near-vertical faces (flange back, rail
    sides below the gauge corner) can never be the contact and are dropped.
    """
    p = np.asarray(points, dtype=float)
    if p[-1, 0] < p[0, 0]:
        p = p[::-1]
        flipped = True
    else:
        flipped = False
    dy = np.diff(p[:, 0])
    dz = np.diff(p[:, 1])
    tmax = math.tan(math.radians(max_slope_deg))
    ok = (dy > 0) & (np.abs(dz) <= tmax * np.maximum(dy, 0.0))
    best = (0, -1)
    start = None
    for k, flag in enumerate(np.append(ok, False)):
        if flag and start is None:
            start = k
        elif not flag and start is not None:
            if k - start > best[1] - best[0]:
                best = (start, k)
            start = None
    i0, i1 = best
    if i1 - i0 < 3:
        raise ProfileError("profile has no single-valued part of >= 4 points")
    kept = p[i0:i1 + 1]
    if flipped:
        n = len(p)
        return kept, n - 1 - i1, n - 1 - i0
    return kept, i0, i1


# ---------------------------------------------------------------------- readers / writers
_KEY = re.compile(r"^\s*([A-Za-z][\w.]*)\s*=\s*([^!]*)")


def read_simpack(path: str | Path, max_slope_deg: float = 85.0) -> Profile:
    """Read a SIMPACK wheel (``.prw``) or rail (``.prr``) profile.

    Honours ``header.type`` (0 rail, 1 wheel), ``shift.y``/``shift.z``,
    ``rotate`` (about x), ``mirror.y``/``mirror.z``, ``inversion`` (point order)
    and ``units.len.f``/``units.ang.f`` (user units per SI unit). SIMPACK profile
    z points **down** (a wheel flange and the rail's underside have z > 0), so the
    surface height is ``-z_file`` for a rail and the radius increment ``+z_file``
    for a wheel. After mirroring, the flange (wheel) or gauge face (rail) must be
    at ``y < 0``: otherwise a :class:`ProfileError` names the file.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="latin-1").splitlines()
    except OSError as exc:
        raise ProfileError(f"{path}: cannot read profile ({exc})") from exc
    keys: dict[str, tuple[str, int]] = {}
    pts: list[tuple[float, float]] = []
    linenos: list[int] = []
    in_points = False
    section = ""
    for no, raw in enumerate(lines, start=1):
        s = raw.strip()
        if not s or s.startswith("!"):
            continue
        low = s.lower()
        if low.endswith(".begin") and not low.startswith("point."):
            section = low[: -len(".begin")]
            continue
        if low.endswith(".end") and not low.startswith("point."):
            section = ""
            continue
        if low.startswith("point.begin"):
            in_points = True
            continue
        if low.startswith("point.end"):
            in_points = False
            continue
        if in_points:
            fields = s.split("!")[0].replace(",", " ").split()
            if not fields:
                continue
            try:
                vals = [float(f) for f in fields]
            except ValueError as exc:
                raise ProfileError(f"{path}, line {no}: cannot parse point {s!r}") from exc
            if len(vals) < 2:
                raise ProfileError(f"{path}, line {no}: point needs y and z, got {s!r}")
            pts.append((vals[0], vals[1]))
            linenos.append(no)
            continue
        m = _KEY.match(s)
        if m:
            key = m.group(1).lower()
            if section == "header":
                key = "header." + key
            keys[key] = (m.group(2).strip().strip("'"), no)

    def num(key: str, default: float) -> float:
        if key not in keys:
            return default
        val, no = keys[key]
        try:
            return float(val)
        except ValueError as exc:
            raise ProfileError(f"{path}, line {no}: {key} = {val!r} is not a number") from exc

    if not pts:
        raise ProfileError(f"{path}: no profile points between point.begin and point.end")
    ptype = int(num("header.type", -1))
    if ptype not in (0, 1):
        line = keys.get("header.type", ("", 0))[1]
        raise ProfileError(
            f"{path}, line {line}: header type = {ptype}; allowed 0 (rail), 1 (wheel)")
    kind: Kind = "wheel" if ptype == 1 else "rail"
    flen = num("units.len.f", 1.0)
    fang = num("units.ang.f", 1.0)
    if flen <= 0 or fang <= 0:
        raise ProfileError(f"{path}: units.len.f = {flen}, units.ang.f = {fang}; allowed > 0")
    p = np.asarray(pts, dtype=float)
    if num("inversion", 0) == 1:
        p = p[::-1]
        linenos = linenos[::-1]
    if num("mirror.y", 0) == 1:
        p[:, 0] = -p[:, 0]
    if num("mirror.z", 0) == 1:
        p[:, 1] = -p[:, 1]
    p[:, 0] += num("shift.y", 0.0)
    p[:, 1] += num("shift.z", 0.0)
    rot = num("rotate", 0.0) / fang
    if rot:
        c, s_ = math.cos(rot), math.sin(rot)
        p = np.column_stack([c * p[:, 0] - s_ * p[:, 1], s_ * p[:, 0] + c * p[:, 1]])
    p = p / flen
    # lateral order must be monotone over the whole file (SIMPACK needs it too)
    dy = np.diff(p[:, 0])
    if not (np.all(dy > 0) or np.all(dy < 0)):
        sgn = np.sign(np.median(dy))
        k = int(np.nonzero(np.sign(dy) != sgn)[0][0]) + 1
        raise ProfileError(
            f"{path}, line {linenos[k]}: lateral coordinate not monotone "
            f"(y = {p[k, 0] * 1e3:.4f} mm after {p[k - 1, 0] * 1e3:.4f} mm)"
        )
    zz = p[:, 1] if kind == "wheel" else -p[:, 1]
    kept, _, _ = single_valued(np.column_stack([p[:, 0], zz]), max_slope_deg)
    prof = Profile(path.stem, kind, kept[:, 0], kept[:, 1], source=str(path))
    _check_orientation(prof, str(path))
    return prof


def _check_orientation(prof: Profile, where: str) -> None:
    """Flange (wheel) / gauge face (rail) must be on the y < 0 side."""
    if prof.kind == "wheel":
        k = int(np.argmax(prof.z))
        if prof.y[k] > 0.5 * (prof.y_min + prof.y_max):
            raise ProfileError(
                f"{where}: wheel flange (largest radius) at y = {prof.y[k] * 1e3:.1f} mm is on "
                "the field side; expected y < 0 (check mirror.y)"
            )
    else:
        k = int(np.argmax(prof.z))
        if not (prof.y_min < prof.y[k] < prof.y_max):
            raise ProfileError(f"{where}: rail head top at the profile end; not a rail head")


def read_xy(path: str | Path, kind: Kind, unit: str = "m") -> Profile:
    """Read plain two-column text ``y z`` in profile coordinates (see module doc).

    ``#`` starts a comment. A header line ``# unit: mm`` overrides ``unit``
    (``m`` or ``mm``).
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except OSError as exc:
        raise ProfileError(f"{path}: cannot read profile ({exc})") from exc
    pts, nos = [], []
    for no, raw in enumerate(lines, start=1):
        s = raw.strip()
        if s.startswith("#"):
            m = re.match(r"#\s*unit\s*[:=]\s*(\w+)", s)
            if m:
                unit = m.group(1)
            continue
        if not s:
            continue
        f = s.replace(",", " ").split()
        try:
            pts.append((float(f[0]), float(f[1])))
        except (ValueError, IndexError) as exc:
            raise ProfileError(f"{path}, line {no}: expected two numbers 'y z', got {s!r}") from exc
        nos.append(no)
    if unit not in ("m", "mm"):
        raise ProfileError(f"{path}: unit {unit!r}; allowed m, mm")
    p = np.asarray(pts, dtype=float) * (1e-3 if unit == "mm" else 1.0)
    if len(p) < 4:
        raise ProfileError(f"{path}: {len(p)} points; need >= 4")
    if p[-1, 0] < p[0, 0]:
        p, nos = p[::-1], nos[::-1]
    bad = np.nonzero(np.diff(p[:, 0]) <= 0)[0]
    if bad.size:
        k = int(bad[0]) + 1
        raise ProfileError(f"{path}, line {nos[k]}: lateral coordinate not strictly monotone")
    prof = Profile(path.stem, kind, p[:, 0], p[:, 1], source=str(path))
    _check_orientation(prof, str(path))
    return prof


def write_xy(profile: Profile, path: str | Path, step: float | None = None) -> None:
    """Write ``profile`` as plain two-column text (m), readable by :func:`read_xy`."""
    y, z = (profile.y, profile.z) if step is None else profile.resampled(step)
    head = (f"# railcosim {profile.kind} profile {profile.name}\n# source: {profile.source}\n"
            "# unit: m\n# y: lateral, field side positive; z: "
            + ("surface height" if profile.kind == "rail" else "rolling-radius increment"))
    np.savetxt(path, np.column_stack([y, z]), fmt="%.17g", header=head[2:], comments="# ")


def load_profile(spec: str, kind: Kind) -> Profile:
    """A built-in profile by name (``new_aar``, ``heumann``, ``worn_rail``) or a file."""
    builtins = {"wheel": {"new_aar": new_aar_wheel, "heumann": heumann_wheel},
                "rail": {"worn_rail": worn_rail}}[kind]
    if spec in builtins:
        return builtins[spec]()
    p = Path(spec)
    if not p.exists():
        raise ProfileError(
            f"{kind} profile {spec!r}: no such file and not a built-in "
            f"(built-ins: {', '.join(builtins)})"
        )
    if p.suffix.lower() in (".prw", ".prr"):
        prof = read_simpack(p)
        if prof.kind != kind:
            raise ProfileError(f"{p}: a {prof.kind} profile where a {kind} profile is needed")
        return prof
    return read_xy(p, kind)


# ---------------------------------------------------------------------- constructors
def _flange(c: Contour, fa: float, flange_height: float, tip_radius: float,
            thickness: float, thickness_height: float, back_radius: float = 0.25 * IN) -> None:
    """Append flank, tip arc, flat top and back corner to a contour heading inward (C-2).

    ``c`` heads inward (decreasing y, rising z) at angle ``pi - fa`` at the end of
    the throat. The flank rises to where a tip arc of ``tip_radius`` reaches the
    top ``flange_height``; a flat top then extends inward so that the flange
    thickness, from the flange back (vertical tangent of the back corner of
    ``back_radius``) to the contour at ``thickness_height``, is ``thickness``.
    """
    rise_tip = tip_radius * (1.0 - math.cos(fa))
    length = (flange_height - c.z - rise_tip) / math.sin(fa)
    if length <= 0:
        raise ProfileError(
            f"flange: throat ends at z = {c.z / IN:.3f} in; flange_height "
            f"{flange_height / IN:.3f} in with tip_radius {tip_radius / IN:.3f} in leaves no "
            "straight flank (reduce throat_radius or tip_radius)"
        )
    c.line(length)
    c.arc(tip_radius, fa)  # convex tip: CCW from heading pi - fa to pi (the top)
    p = c.array()
    rising = p[:, 1] < thickness_height
    if rising.all() or not rising.any():
        raise ProfileError(f"flange: thickness_height {thickness_height / IN:.3f} in is not on "
                           "the rising flange contour")
    k = int(np.nonzero(~rising)[0][0])
    y_h = p[k - 1, 0] + (thickness_height - p[k - 1, 1]) * (p[k, 0] - p[k - 1, 0]) / (
        p[k, 1] - p[k - 1, 1])
    flat = thickness - (y_h - c.y) - back_radius
    if flat < 0:
        raise ProfileError(
            f"flange: flange_thickness {thickness / IN:.4f} in is below the minimum "
            f"{(y_h - c.y + back_radius) / IN:.4f} in for these flank/tip dimensions")
    if flat > 0:
        c.line(flat)
    c.arc(back_radius, math.pi / 2.0)  # back corner down to the vertical flange back


def _finish_wheel(c: Contour, field_y: float, name: str, source: str, params: dict) -> Profile:
    pts = c.array()[::-1]  # increasing y: flange back first
    kept, _, _ = single_valued(pts, 89.0)
    # flange thickness at thickness_height above the tape-line radius, from the back
    yb = float(pts[0, 0])
    params = dict(params, flange_back_y=yb)
    prof = Profile(name, "wheel", kept[:, 0], kept[:, 1], source=source, params=params)
    del field_y
    return prof


def flange_thickness_at(profile: Profile, height: float) -> float:
    """Flange thickness [m] from the flange back to the flank at ``height`` above z = 0."""
    k = int(np.argmax(profile.z))
    yy, zz = profile.y[k:], profile.z[k:]
    j = int(np.nonzero(zz <= height)[0][0])
    y_at = yy[j - 1] + (height - zz[j - 1]) * (yy[j] - yy[j - 1]) / (zz[j] - zz[j - 1])
    return float(y_at - profile.params.get("flange_back_y", profile.y_min))


def new_aar_wheel(
    taper: float = 1.0 / 20.0,
    tread_inner_length: float = 1.0 * IN,
    throat_radius: float = 0.625 * IN,
    flange_angle_deg: float = 75.0,
    flange_height: float = 1.0 * IN,
    flange_thickness: float = 1.32106 * IN,
    thickness_height: float = 0.375 * IN,
    tip_radius: float = 0.375 * IN,
    field_width: float = 3.0 * IN,
    name: str = "new_aar",
) -> Profile:
    """New AAR-type wheel from lines and arcs (model.md §2.1, C-1, C-2).

    Profile coordinates: origin at the tape line (nominal radius), ``z`` = radius
    increment, flange at ``y < 0``. Built from the field edge inward:

    * tread: the cone ``z = -taper*y`` from ``y = field_width`` to
      ``y = -tread_inner_length``;
    * throat: concave arc of ``throat_radius`` turning the tread into the flank;
    * flank: straight, at ``flange_angle_deg`` to the axle;
    * tip: convex arc of ``tip_radius`` from the flank to the flange top at
      ``flange_height``, a flat top and a 1/4 in back corner, the flat sized so the
      flange thickness measured from the flange back at ``thickness_height``
      above the tape-line radius is ``flange_thickness`` (C-2).

    Defaults: 1:20 taper and flange height 1 in (model.md §2.1), 75 deg flange
    angle, 5/8 in throat radius (typical North American contour). The flange
    thickness is the one adjusted dimension: the quoted 1 5/32 in gives a flange
    clearance of 0.46 in on :func:`worn_rail` at 56.5 in gauge and 53 3/8 in
    back-to-back; 1.3211 in gives the paper's 0.32 in (docs/model.md §2.1).
    """
    for nm, val in (("taper", taper), ("tread_inner_length", tread_inner_length),
                    ("throat_radius", throat_radius), ("flange_height", flange_height),
                    ("flange_thickness", flange_thickness), ("field_width", field_width)):
        if not (val > 0 and math.isfinite(val)):
            raise ProfileError(f"new_aar_wheel: {nm} = {val!r}; allowed > 0 and finite")
    if not 45.0 < flange_angle_deg < 89.0:
        raise ProfileError(
            f"new_aar_wheel: flange_angle_deg = {flange_angle_deg}; allowed (45, 89)")
    fa = math.radians(flange_angle_deg)
    t0 = math.atan(taper)
    c = Contour(field_width, -taper * field_width, math.pi - t0)  # heading inward, rising
    c.line((field_width + tread_inner_length) / math.cos(t0))
    c.arc(throat_radius, -(fa - t0))  # concave throat: clockwise turn toward the flank
    _flange(c, fa, flange_height, tip_radius, flange_thickness, thickness_height)
    params = dict(taper=taper, tread_inner_length=tread_inner_length,
                  throat_radius=throat_radius, flange_angle_deg=flange_angle_deg,
                  flange_height=flange_height, flange_thickness=flange_thickness,
                  thickness_height=thickness_height, tip_radius=tip_radius,
                  field_width=field_width)
    return _finish_wheel(c, field_width, name, "new_aar_wheel()", params)


def heumann_wheel(
    tape_slope: float = 1.0 / 20.0,
    tread_radius: float = 13.1205 * IN,
    tread_end_slope_deg: float = 7.0,
    throat_radius: float = 0.85 * IN,
    flange_angle_deg: float = 70.0,
    flange_height: float = 1.125 * IN,
    flange_thickness: float = 1.15625 * IN,
    thickness_height: float = 0.375 * IN,
    tip_radius: float = 0.375 * IN,
    field_width: float = 3.0 * IN,
    cone_length: float = 0.12935 * IN,
    name: str = "heumann",
) -> Profile:
    """Heumann-type wheel: arc tread, throat arc larger than the rail corner (C-1, C-2).

    Heumann's idea (model.md §2.1): every part of the contour from tread to flange is
    slightly less curved than the part of the rail head it meets, so the contact
    point moves continuously from tread to flange (single-point contact). Built
    from the tape line (slope ``tape_slope``) in both directions:

    * tread: a concave arc of ``tread_radius`` (larger than the rail crown radius),
      from where its slope is zero (a cylinder continues to the field edge) to
      where its slope reaches ``tread_end_slope_deg``;
    * a cone of ``cone_length`` at that slope (positions the tread over the rail
      crown for the given gauge and back-to-back: conformal treads are sensitive
      to lateral alignment, docs/model.md §2.1);
    * throat: a concave arc of ``throat_radius`` (larger than the rail gauge-corner
      radius) turning into the flank at ``flange_angle_deg``;
    * flank and tip as for :func:`new_aar_wheel`.

    Calibrated defaults (docs/model.md §2.1): ``tread_radius`` = 13.1205 in makes
    the equivalent conicity on :func:`worn_rail` the paper's 0.20 at 1 mm
    amplitude; ``cone_length`` = 0.1294 in puts the tape line over the rail point
    of the same slope when the wheelset is centred (56.5 in gauge, 53 3/8 in
    back-to-back). The 1:20 tape slope keeps the contact on the tread arc over
    +-1.7 mm, so the conicity is nearly amplitude-independent there.
    """
    for nm, val in (("tread_radius", tread_radius), ("throat_radius", throat_radius),
                    ("flange_height", flange_height), ("flange_thickness", flange_thickness),
                    ("field_width", field_width)):
        if not (val > 0 and math.isfinite(val)):
            raise ProfileError(f"heumann_wheel: {nm} = {val!r}; allowed > 0 and finite")
    fa = math.radians(flange_angle_deg)
    t0 = math.atan(tape_slope)
    te = math.radians(tread_end_slope_deg)
    if not t0 < te < fa:
        raise ProfileError(f"heumann_wheel: tread_end_slope_deg = {tread_end_slope_deg}; "
                           f"allowed between the tape slope and the flange angle")
    # field side: the tread arc flattens outward until its slope is zero, then a
    # cylinder to the field edge (no false flange). Concave outward = CCW turn.
    cf = Contour(0.0, 0.0, -t0)
    cf.arc(tread_radius, t0)
    cf.line(max(field_width - cf.y, 0.0))
    field_pts = cf.array()[::-1]  # from the field edge to the tape line
    c = Contour(0.0, 0.0, math.pi - t0)
    c.pts = [tuple(p) for p in field_pts]
    c.arc(tread_radius, -(te - t0))  # inward, turning clockwise (steeper)
    if cone_length > 0:
        c.line(cone_length)
    c.arc(throat_radius, -(fa - te))
    _flange(c, fa, flange_height, tip_radius, flange_thickness, thickness_height)
    params = dict(tape_slope=tape_slope, tread_radius=tread_radius,
                  tread_end_slope_deg=tread_end_slope_deg, throat_radius=throat_radius,
                  flange_angle_deg=flange_angle_deg, flange_height=flange_height,
                  flange_thickness=flange_thickness, thickness_height=thickness_height,
                  tip_radius=tip_radius, field_width=field_width, cone_length=cone_length)
    return _finish_wheel(c, field_width, name, "heumann_wheel()", params)


def worn_rail(
    crown_radius: float = 10.0 * IN,
    corner_radius: float = 0.75 * IN,
    head_width: float = 3.0 * IN,
    side_depth: float = 1.5 * IN,
    inclination: float = 1.0 / 40.0,
    name: str = "worn_rail",
) -> Profile:
    """Worn rail head from arcs (model.md §2.1, C-1), canted inward by ``inclination``.

    Upright head: a crown arc of ``crown_radius`` (top at the origin), joined on
    both sides by gauge/field-corner arcs of ``corner_radius`` tangent to the crown
    and to vertical side faces ``head_width`` apart, down to ``side_depth``. Wear
    of the gauge corner is represented by its radius (3/4 in against about 1/2 in
    for a new North American head) and a 10 in crown. The head is then rotated
    about the crown top by ``atan(inclination)`` so that its top faces the track
    centre (1:40 is the North American cant, model.md §2.1). Rail coordinates: origin
    at the crown top, ``y`` toward the field side, ``z`` up.
    """
    for nm, val in (("crown_radius", crown_radius), ("corner_radius", corner_radius),
                    ("head_width", head_width), ("side_depth", side_depth)):
        if not (val > 0 and math.isfinite(val)):
            raise ProfileError(f"worn_rail: {nm} = {val!r}; allowed > 0 and finite")
    if not (abs(inclination) < 0.2 and math.isfinite(inclination)):
        raise ProfileError(f"worn_rail: inclination = {inclination!r}; allowed |i| < 0.2")
    half = head_width / 2.0
    if corner_radius >= half or crown_radius <= corner_radius:
        raise ProfileError("worn_rail: need corner_radius < head_width/2 < crown_radius")
    # corner arc centre at (half - rc, zc) with |c - crown centre| = Rcr - rc
    rc, rcr = corner_radius, crown_radius
    dy = half - rc
    dz = math.sqrt((rcr - rc) ** 2 - dy ** 2)  # crown centre at (0, -rcr)
    phi = math.atan2(dy, dz)  # polar angle of the junction from the crown centre
    # build from the gauge side (y < 0) bottom upward, heading +z, then over the top
    c = Contour(-half, -rcr + dz - side_depth, math.pi / 2.0)
    c.line(side_depth)
    c.arc(rc, -(math.pi / 2.0 - phi))      # gauge corner (convex: clockwise)
    c.arc(rcr, -2.0 * phi)                 # crown
    c.arc(rc, -(math.pi / 2.0 - phi))      # field corner
    c.line(side_depth)
    pts = c.array()
    a = math.atan(inclination)
    ca, sa = math.cos(a), math.sin(a)
    # canted inward: rotate counter-clockwise (normal tilts toward -y, the track centre)
    rot = np.column_stack([ca * pts[:, 0] - sa * pts[:, 1], sa * pts[:, 0] + ca * pts[:, 1]])
    kept, _, _ = single_valued(rot, 85.0)
    return Profile(name, "rail", kept[:, 0], kept[:, 1], source="worn_rail()",
                   params=dict(crown_radius=crown_radius, corner_radius=corner_radius,
                               head_width=head_width, side_depth=side_depth,
                               inclination=inclination))


def rotated(profile: Profile, inclination: float) -> Profile:
    """A rail profile canted inward by ``atan(inclination)`` about its origin."""
    a = math.atan(inclination)
    ca, sa = math.cos(a), math.sin(a)
    y, z = profile.y, profile.z
    pts = np.column_stack([ca * y - sa * z, sa * y + ca * z])
    kept, _, _ = single_valued(pts, 85.0)
    return Profile(profile.name, profile.kind, kept[:, 0], kept[:, 1],
                   source=f"{profile.source} rotated by atan({inclination})",
                   params=dict(profile.params, inclination=inclination))


def wheel_back_offset(profile: Profile) -> float:
    """Distance from the flange back face to the profile origin [m] (> 0).

    Known only for the constructed profiles (their ``flange_back_y``). A profile
    read from a file stores only its single-valued part: the near-vertical flange
    back is trimmed (or, as in some published files, commented out), so its first
    point is not the flange back and the position is never inferred from it.
    """
    yb = profile.params.get("flange_back_y")
    if yb is None:
        raise ProfileError(
            f"wheel profile {profile.name!r} ({profile.source or 'no source'}): the flange-back "
            "position is not known (a file profile's first point is not the flange back); "
            "give it: --flange-back-mm (contact-table) or PairSetup(back_offset=...), the "
            "distance from the flange back face to the profile origin [m], e.g. 70 mm for "
            "S1002 with its origin at the taping line")
    return -float(yb)
