"""Variable table of Track.fmu (docs/interfaces.md is generated from it)."""

from __future__ import annotations

from ..common.variables import Var
from .track_geometry import FT, IN

N_WHEELSETS = 4  #: wheelsets the built FMU serves (structural: fixed at build)
N_STATIONS = N_WHEELSETS + 3  #: wheelsets, truck 1, truck 2, carbody

_W = N_WHEELSETS
_S = N_STATIONS

VARIABLES: tuple[Var, ...] = (
    # ---------------------------------------------------------------- parameters
    Var("layout", "parameter", type="String", start="curve",
        description="'curve' (tangent, spiral, curve, exit spiral, tangent) or 'tangent'"),
    Var("hand", "parameter", type="String", start="left",
        description="direction the curve turns: 'left' (kappa > 0) or 'right' (kappa < 0)"),
    Var("tangent_length", "parameter", "m", 50.0,
        "tangent before the entry spiral; the spiral starts at s = tangent_length"),
    Var("spiral_length", "parameter", "m", 150.0 * FT, "entry spiral length (> 0)"),
    Var("curve_length", "parameter", "m", 200.0, "constant-radius curve length (>= 0)"),
    Var("exit_spiral_length", "parameter", "m", 150.0 * FT, "exit spiral length (> 0)"),
    Var("track_length", "parameter", "m", 0.0,
        "total track length; 0: end of exit spiral + 50 m"),
    Var("curve_radius", "parameter", "m", 0.0,
        "body-of-curve radius; 0: use curve_degrees (exactly one of the two > 0)"),
    Var("curve_degrees", "parameter", "1", 10.0,
        "degrees of curvature, 100 ft chord definition (model.md T-1); 0: use curve_radius"),
    Var("superelevation", "parameter", "m", 6.0 * IN, "cant height in the body of the curve"),
    Var("contact_spacing", "parameter", "m", 2 * 2.32 * FT,
        "lateral distance between the contact points of the two rails (2a)"),
    Var("k_rail", "parameter", "N/m", 1.0e7 * 4.4482216152605 / FT,
        "lateral stiffness of each rail under each wheel (the massless rails are integrated "
        "by the contact FMU, model.md §1.2)"),
    Var("c_rail", "parameter", "N.s/m", 1.0e4 * 4.4482216152605 / FT,
        "lateral damping of each rail under each wheel"),
    Var("n_wheelsets", "parameter", type="Integer", start=_W,
        description=f"number of wheelsets (structural; this build: {_W})"),
    Var("n_stations", "parameter", type="Integer", start=_S,
        description=f"number of stations (structural; this build: {_S})"),
    # ---------------------------------------------------------------- inputs
    Var("s_station", "input", "m", 0.0,
        "along-track position of each station (wheelsets 1..4, truck 1, truck 2, carbody)",
        size=_S),
    # ---------------------------------------------------------------- outputs
    Var("kappa", "output", "1/m", description="track curvature at each station (T-6)",
        size=_S, depends_on=("s_station",)),
    Var("dkappa_ds", "output", "1/m2", description="along-track rate of curvature (T-6)",
        size=_S, depends_on=("s_station",)),
    Var("phi_se", "output", "rad", description="superelevation (cant) angle (T-6)",
        size=_S, depends_on=("s_station",)),
    Var("dphi_se_ds", "output", "rad/m", description="along-track rate of cant angle (T-6)",
        size=_S, depends_on=("s_station",)),
    Var("k_rail_L", "output", "N/m", description="local lateral stiffness of the left rail",
        size=_W),
    Var("k_rail_R", "output", "N/m", description="local lateral stiffness of the right rail",
        size=_W),
    Var("c_rail_L", "output", "N.s/m", description="local lateral damping of the left rail",
        size=_W),
    Var("c_rail_R", "output", "N.s/m", description="local lateral damping of the right rail",
        size=_W),
)
