"""Parameter table of Track.fmu: names, units, defaults and allowed values (model.md §1.1, §1.2).

The defaults are the study's curve entry (docs/model.md §1.1, "Defaults"): a
150 ft faired spiral into a 10 deg curve with 6 in of superelevation on stiff
rails; where the study is silent (the tangent before the spiral, the length of
the curve), the lengths the scenarios in ``scenarios/paper`` give, 100 ft and
1500 ft. The layout's rules between parameters (a spiral no longer than
``pi R``, the cant angle, the layout fitting in ``track_length``) are
``geometry.TrackLayout``'s.

Read by the variable table (``interface.py``), the slave's ``configure``,
``geometry`` (its defaults and checks) and the scenario loader.
"""

from __future__ import annotations

from ..common.operating_point import TANGENT_LENGTH
from ..common.parameters import Bounds, Param, rows
from ..common.rails import C_RAIL, K_RAIL
from ..common.stations import N_STATIONS_PARAM, N_WHEELSETS_PARAM
from ..common.units import FT, IN

LAYOUTS = ("curve", "tangent")
HANDS = ("left", "right")
#: the length of a spiral: > 0 and at most 2000 m (no railway transition comes near;
#: a larger value is a unit mistake); the layout also bounds it by pi R
_SPIRAL = Bounds(0.0, 2000.0)

PARAMETERS: tuple[Param, ...] = (
    Param("layout", type="String", default="curve", choices=LAYOUTS,
          description="'curve' (tangent, spiral, curve, exit spiral, tangent) or 'tangent'"),
    Param("hand", type="String", default="left", choices=HANDS,
          description="direction the curve turns: 'left' (kappa > 0) or 'right' (kappa < 0)"),
    Param("tangent_length", "m", TANGENT_LENGTH,
          "tangent before the entry spiral; the spiral starts at s = tangent_length",
          bounds=Bounds(0.0, low_open=False)),
    Param("spiral_length", "m", 150.0 * FT, "entry spiral length (also <= pi R, T-4)",
          bounds=_SPIRAL),
    Param("curve_length", "m", 1500.0 * FT, "constant-radius curve length",
          bounds=Bounds(0.0, low_open=False)),
    Param("exit_spiral_length", "m", 150.0 * FT, "exit spiral length (also <= pi R, T-4)",
          bounds=_SPIRAL),
    Param("track_length", "m", 0.0, "total track length; 0: end of exit spiral + 50 m",
          bounds=Bounds(0.0, low_open=False)),
    Param("curve_radius", "m", 0.0,
          "body-of-curve radius (on a curve exactly one of curve_radius and curve_degrees "
          "is > 0)",
          bounds=Bounds(10.0, 1.0e6), off=0.0, off_meaning="use curve_degrees"),
    Param("curve_degrees", "1", 10.0,
          "degrees of curvature, 100 ft chord definition (model.md T-1)",
          bounds=Bounds(0.0, 60.0), off=0.0, off_meaning="use curve_radius", quantity="deg"),
    Param("superelevation", "m", 6.0 * IN,
          "cant height in the body of the curve (cant angle <= 0.25 rad, T-2)",
          bounds=Bounds(0.0, low_open=False)),
    Param("contact_spacing", "m", 2 * 2.32 * FT,
          "lateral distance between the contact points of the two rails (2a)",
          bounds=Bounds(1.0, 2.0)),
    K_RAIL,
    C_RAIL,
    N_WHEELSETS_PARAM,
    N_STATIONS_PARAM,
)

#: the rows by name
ROWS = rows(PARAMETERS)
