"""Wheel and rail profiles: the type, its single-valued part and measures (model.md §2.1).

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
:func:`single_valued`), with a cubic spline giving slope and curvature. The
profile files are read and written by ``profile_files``, the built-in profiles
constructed by ``builtin_profiles``.
This module is for preprocessing only (scipy allowed); the FMU run time never
imports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline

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


def flange_thickness_at(profile: Profile, height: float) -> float:
    """Flange thickness [m] from the flange back to the flank at ``height`` above z = 0."""
    k = int(np.argmax(profile.z))
    yy, zz = profile.y[k:], profile.z[k:]
    j = int(np.nonzero(zz <= height)[0][0])
    y_at = yy[j - 1] + (height - zz[j - 1]) * (yy[j] - yy[j - 1]) / (zz[j] - zz[j - 1])
    return float(y_at - profile.params.get("flange_back_y", profile.y_min))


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
