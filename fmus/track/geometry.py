"""Smooth track layout: curvature and superelevation along the track (model.md §1.1).

Pure functions of the arc length ``s`` [m] along the centreline; vectorised over
``s``. Sign conventions: docs/model.md §0 (``κ > 0`` turns left, ``φ_se > 0``
banks toward ``+y``). Defaults and the allowed value of each parameter are the
rows of ``parameters.py``; the rules between parameters are here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ..common.jit import jitable
from ..common.parameters import Bounds, plain
from ..common.units import FT, G0
from .parameters import ROWS

_DEGREES, _RADIUS = ROWS["curve_degrees"], ROWS["curve_radius"]

#: the outputs of :func:`station_geometry`, in its order (Track.fmu's names)
GEOMETRY_OUTPUTS = ("kappa", "dkappa_ds", "phi_se", "dphi_se_ds")

CHORD_100FT = 100.0 * FT  #: chord of the degree-of-curvature definition [m]

#: Largest cant angle accepted: 0.25 rad (14.3 deg). Beyond it a vehicle at rest
#: carries more than about a quarter of its weight as a track-plane component;
#: no transit or main-line track comes near (max. cant ~ 6-7 in on 56.5 in).
MAX_CANT_ANGLE = 0.25


class TrackParameterError(ValueError):
    """A layout parameter outside its allowed range (message names both).

    ``name``: the parameter (as the FMU names it) the message is about.
    """

    def __init__(self, message: str, name: str | None = None) -> None:
        super().__init__(message)
        self.name = name


def _check(name: str, value: Any) -> None:
    """Raise TrackParameterError if the table row ``name`` refuses ``value``."""
    problem = ROWS[name].problem(value)
    if problem is not None:
        raise TrackParameterError(problem, name)


def _default(name: str) -> Any:
    return ROWS[name].default


def radius_from_degrees(degrees: float) -> float:
    """Curve radius [m] from degrees of curvature, chord definition (model.md T-1).

    ``R = (c/2) / sin(D/2)`` with ``c`` = 100 ft chord: the North American
    railroad definition. 10 deg gives 573.7 ft (the paper: 575 ft).
    """
    bounds = _DEGREES.bounds or Bounds()
    if not bounds.contains(degrees):
        raise TrackParameterError(
            f"curve_degrees = {degrees!r}; allowed: {bounds.text('deg')}", "curve_degrees")
    return 0.5 * CHORD_100FT / math.sin(math.radians(degrees) / 2.0)


def cant_angle(superelevation: float, contact_spacing: float) -> float:
    """Cant angle [rad] from cant height ``h`` over contact-point spacing ``2a`` (T-2).

    ``φ = asin(h / 2a)``: the rail heads are the two legs of a right triangle of
    hypotenuse ``2a`` (the lateral distance between the contact points). The
    cant angle is at most :data:`MAX_CANT_ANGLE`.
    """
    _check("contact_spacing", contact_spacing)
    _check("superelevation", superelevation)
    limit = contact_spacing * math.sin(MAX_CANT_ANGLE)
    if superelevation > limit:
        raise TrackParameterError(
            f"superelevation = {superelevation!r} m; allowed: <= {limit:.4f} m "
            f"(cant angle <= {MAX_CANT_ANGLE} rad on contact spacing {contact_spacing} m)",
            "superelevation")
    return math.asin(superelevation / contact_spacing)


def balance_speed(radius: float, superelevation: float, contact_spacing: float) -> float:
    """Balance speed [m/s] of a curve (T-3): ``V_b = sqrt(g R tan φ)``, ``a_y = 0`` in (0-1)."""
    if not (math.isfinite(radius) and radius > 0.0):
        raise TrackParameterError(f"radius = {radius!r} m; allowed: > 0", "curve_radius")
    return math.sqrt(G0 * radius * math.tan(cant_angle(superelevation, contact_spacing)))


@jitable
def faired_ramp(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quadratically faired ramp ``f(u)`` on ``[0, 1]`` and its slope ``f'(u)`` (T-4).

    ``f = 2u²`` for ``u <= 1/2``, ``f = 1 - 2(1-u)²`` above; ``f(0)=0``, ``f(1)=1``,
    ``f'(0) = f'(1) = 0``, value and slope continuous at ``u = 1/2``. Clipped to
    ``[0, 1]`` outside. Written for arrays and scalars alike (``common/jit.py``
    ``jitable``): ``m = min(u, 1-u)`` is the distance to the nearer end, so
    ``f'= 4m`` on both halves, and the half is chosen by exact 0/1 weights.
    """
    u = np.minimum(np.maximum(u, 0.0), 1.0)
    m = np.minimum(u, 1.0 - u)  # u on the first half, 1 - u (exact there) on the second
    rising = (u <= 0.5) * 1.0  # 1 on the first half, 0 on the second
    g = 2.0 * m * m
    return rising * g + (1.0 - rising) * (1.0 - g), 4.0 * m


@jitable
def layout_shape(s, spiral_start, spiral_length, curve_end, exit_end, exit_length):
    """Normalised shape ``g(s)`` in [0, 1] and ``dg/ds`` [1/m] of the layout (T-5).

    ``g`` rises along the entry spiral (``spiral_length`` [m] from ``spiral_start``)
    by the faired ramp, is 1 in the body of the curve (up to ``curve_end``) and falls
    along the exit spiral (``exit_length``, ending at ``exit_end``) by the mirrored
    ramp. Arrays or scalars ``s`` [m] (``jitable``).
    """
    f_in, fp_in = faired_ramp((s - spiral_start) / spiral_length)
    f_out, fp_out = faired_ramp((exit_end - s) / exit_length)
    entry = (s < curve_end) * 1.0  # the entry half of the layout: exact 0/1 weights
    return (np.minimum(f_in, f_out),
            entry * (fp_in / spiral_length) + (1.0 - entry) * (-fp_out / exit_length))


@jitable
def station_geometry(s, spiral_start, spiral_length, curve_end, exit_end, exit_length,
                     k_c, phi_c):
    """Curvature, cant and their along-track rates at ``s`` [m] (T-6).

    ``κ = κ_c g(s)``, ``φ_se = φ_c g(s)`` with the shape of :func:`layout_shape`;
    ``k_c`` [1/m], ``phi_c`` [rad] the signed body-of-curve values. Returns
    ``(kappa, dkappa_ds, phi_se, dphi_se_ds)``, arrays or scalars as ``s``.
    """
    g, dg = layout_shape(s, spiral_start, spiral_length, curve_end, exit_end, exit_length)
    return k_c * g, k_c * dg, phi_c * g, phi_c * dg


#: the order of the values :attr:`TrackLayout.shape_parameters` holds
SHAPE_PARAMETERS = ("spiral_start", "spiral_length", "curve_end", "exit_end",
                    "exit_spiral_length", "curvature", "cant")


@dataclass(frozen=True)
class TrackLayout:
    """Tangent, entry spiral, constant-radius curve, exit spiral, tangent (model.md §1.1).

    Lengths [m] along the centreline. ``radius`` [m] is the body-of-curve radius,
    ``superelevation`` [m] the cant height there, ``contact_spacing`` [m] the
    lateral distance between the two rails' contact points (2a). ``hand`` is the
    direction the curve turns. ``kind="tangent"`` is straight track throughout.
    ``track_length`` [m] is the total length (0: the layout's end plus 50 m of
    tangent); positions before 0 or beyond the layout are tangent. Defaults and
    each value's allowed range: ``parameters.py``; the rules between them
    (each spiral at most a quarter circle, the cant angle, the layout within
    ``track_length``) are checked here.
    """

    kind: Literal["curve", "tangent"] = _default("layout")
    hand: Literal["left", "right"] = _default("hand")
    tangent_length: float = _default("tangent_length")
    spiral_length: float = _default("spiral_length")
    curve_length: float = _default("curve_length")
    exit_spiral_length: float = _default("exit_spiral_length")
    radius: float = radius_from_degrees(_default("curve_degrees"))
    superelevation: float = _default("superelevation")
    contact_spacing: float = _default("contact_spacing")
    track_length: float = _default("track_length")

    def __post_init__(self) -> None:
        _check("layout", self.kind)
        _check("hand", self.hand)
        for name in ("tangent_length", "spiral_length", "curve_length", "exit_spiral_length",
                     "track_length"):
            _check(name, getattr(self, name))
        if self.kind == "curve":
            bounds = _RADIUS.bounds or Bounds()
            if not bounds.contains(self.radius):
                raise TrackParameterError(
                    f"curve_radius = {self.radius!r} m; allowed: {bounds.text('m')}",
                    "curve_radius")
            for name in ("spiral_length", "exit_spiral_length"):
                length = getattr(self, name)
                if length > math.pi * self.radius:
                    raise TrackParameterError(
                        f"{name} = {length!r} m; allowed: <= pi*R = "
                        f"{math.pi * self.radius:.1f} m (the spiral turns kappa_c*L/2; more "
                        "than a quarter circle is not a transition)", name)
        if self.track_length > 0.0 and self.exit_end > self.track_length:
            raise TrackParameterError(
                f"spiral_length/curve_length: tangent + spirals + curve = {self.exit_end:.3f} m "
                f"is longer than track_length = {self.track_length!r} m; allowed: the layout "
                "fits in the track", "track_length"
            )
        cant_angle(self.superelevation, self.contact_spacing)  # validates both

    # -------------------------------------------------------------- derived values
    @property
    def sign(self) -> float:
        """+1 for a left-hand curve, -1 for right-hand (docs/model.md §0)."""
        return 1.0 if self.hand == "left" else -1.0

    @property
    def curvature(self) -> float:
        """Signed body-of-curve curvature [1/m]."""
        return 0.0 if self.kind == "tangent" else self.sign / self.radius

    @property
    def cant(self) -> float:
        """Signed body-of-curve cant angle [rad]."""
        if self.kind == "tangent":
            return 0.0
        return self.sign * cant_angle(self.superelevation, self.contact_spacing)

    @property
    def spiral_start(self) -> float:
        return self.tangent_length

    @property
    def curve_start(self) -> float:
        return self.tangent_length + self.spiral_length

    @property
    def curve_end(self) -> float:
        return self.curve_start + self.curve_length

    @property
    def exit_end(self) -> float:
        return self.curve_end + self.exit_spiral_length

    @property
    def length(self) -> float:
        """Total track length [m]."""
        return self.track_length if self.track_length > 0.0 else self.exit_end + 50.0

    # -------------------------------------------------------------- evaluation
    @property
    def shape_parameters(self) -> np.ndarray:
        """The arguments of :func:`station_geometry` after ``s``, in the order of
        :data:`SHAPE_PARAMETERS` (the compiled kernel's array)."""
        return np.array([float(getattr(self, name)) for name in SHAPE_PARAMETERS])

    def shape(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Normalised shape ``g(s)`` in [0, 1] and ``dg/ds`` [1/m] (T-5, :func:`layout_shape`)."""
        return layout_shape(np.asarray(s, dtype=float), self.spiral_start, self.spiral_length,
                            self.curve_end, self.exit_end, self.exit_spiral_length)

    def geometry(self, s: np.ndarray) -> dict[str, np.ndarray]:
        """Curvature, cant and their along-track rates at positions ``s`` [m] (T-6).

        Returns ``kappa`` [1/m], ``dkappa_ds`` [1/m2], ``phi_se`` [rad],
        ``dphi_se_ds`` [rad/m], arrays shaped like ``s`` (:func:`station_geometry`).
        """
        values = station_geometry(np.asarray(s, dtype=float), *self.shape_parameters)
        return dict(zip(GEOMETRY_OUTPUTS, values, strict=True))

    def balance_speed(self) -> float:
        """Balance speed of the body of the curve [m/s] (T-3); 0 on tangent track."""
        if self.kind == "tangent":
            return 0.0
        return balance_speed(self.radius, self.superelevation, self.contact_spacing)


def layout_from_values(v: Mapping[str, Any]) -> TrackLayout:
    """The layout from Track.fmu's parameter values (``parameters.py`` names).

    Exactly one of ``curve_radius`` and ``curve_degrees`` is > 0 on a curve; on
    tangent track the curve's radius and superelevation are not used. Values may
    be numbers or 0-d arrays (the slave's). Raises :class:`TrackParameterError`.
    """
    def value(name: str) -> Any:
        return plain(v[name])

    radius, degrees = float(value("curve_radius")), float(value("curve_degrees"))
    kind = str(value("layout"))
    if kind == "curve":
        _check("curve_radius", radius)
        _check("curve_degrees", degrees)
        if (radius > 0.0) == (degrees > 0.0):
            raise TrackParameterError(
                f"curve_radius = {radius!r} m, curve_degrees = {degrees!r}; allowed: "
                "exactly one of them > 0", "curve_radius"
            )
        if degrees > 0.0:
            radius = radius_from_degrees(degrees)
    return TrackLayout(
        kind=kind,  # type: ignore[arg-type]
        hand=str(value("hand")),  # type: ignore[arg-type]
        tangent_length=float(value("tangent_length")),
        spiral_length=float(value("spiral_length")),
        curve_length=float(value("curve_length")),
        exit_spiral_length=float(value("exit_spiral_length")),
        radius=radius if kind == "curve" else 1.0,
        superelevation=float(value("superelevation")) if kind == "curve" else 0.0,
        contact_spacing=float(value("contact_spacing")),
        track_length=float(value("track_length")),
    )
