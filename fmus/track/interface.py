"""Variable table of Track.fmu (docs/interfaces.md is generated from it; model.md §1).

The parameters are the rows of ``parameters.py``.
"""

from __future__ import annotations

from ..common.stations import N_STATIONS, N_WHEELSETS
from ..common.variables import Var
from .parameters import PARAMETERS

_W = N_WHEELSETS
_S = N_STATIONS

VARIABLES: tuple[Var, ...] = (
    # ---------------------------------------------------------------- parameters
    *(p.var() for p in PARAMETERS),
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
