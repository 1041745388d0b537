"""The built-in profiles, from lines and arcs: new AAR and Heumann wheels, worn rail (§2.1).

Parametric constructors (model.md §2.1, C-1, C-2) on a tangent-continuous
:class:`Contour`, in the profile coordinates of ``profiles``. Their defaults are
the calibrated dimensions (docs/calibration.md). Preprocessing only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...common.units import IN
from .profiles import Profile, ProfileError, single_valued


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
