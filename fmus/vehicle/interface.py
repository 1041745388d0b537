"""Variable table of Vehicle.fmu (docs/interfaces.md is generated from it; model.md §3).

The parameters are the rows of ``parameters.py``.
"""

from __future__ import annotations

from ..common.stations import N_STATIONS, N_TRUCKS, N_WHEELSETS
from ..common.variables import Var
from .parameters import PARAMETERS

_W, _T, _S = N_WHEELSETS, N_TRUCKS, N_STATIONS
_GEOM = ("kappa", "dkappa_ds", "phi_se", "dphi_se_ds")

VARIABLES: tuple[Var, ...] = (
    # ---------------------------------------------------------------- parameters
    *(p.var() for p in PARAMETERS),
    # ---------------------------------------------------------------- inputs
    Var("Fy_ws", "input", "N", 0.0,
        "resultant lateral force (+y) of the rails on each wheelset, track frame", size=_W),
    Var("Mz_ws", "input", "N.m", 0.0,
        "yaw moment (+z) of the contact forces about each wheelset centre", size=_W),
    Var("Tspin_ws", "input", "N.m", 0.0,
        "torque of the creep forces about each axle, positive accelerates the spin", size=_W),
    Var("kappa", "input", "1/m", 0.0, "track curvature at each station (> 0: left curve)",
        size=_S),
    Var("dkappa_ds", "input", "1/m2", 0.0, "along-track rate of curvature at each station",
        size=_S),
    Var("phi_se", "input", "rad", 0.0,
        "superelevation angle at each station (> 0 lowers the left rail)", size=_S),
    Var("dphi_se_ds", "input", "rad/m", 0.0,
        "along-track rate of superelevation angle at each station", size=_S),
    Var("dFy_dvy_ws", "input", "N.s/m", 0.0,
        "optional: d(Fy_ws)/d(vy_ws) of the contact (creep damping, usually < 0); the "
        "held force is corrected linearly within the step (V-19); 0: held", size=_W),
    Var("dMz_ddpsi_ws", "input", "N.m.s/rad", 0.0,
        "optional: d(Mz_ws)/d(dpsi_ws) of the contact (V-19); 0: held", size=_W),
    Var("dTspin_domega_ws", "input", "N.m.s/rad", 0.0,
        "optional: d(Tspin_ws)/d(omega_ws) of the contact (V-19); 0: estimated from "
        "creep_f11_estimate", size=_W),
    Var("dFy_dy_ws", "input", "N/m", 0.0,
        "optional: d(Fy_ws)/d(y_ws) of the contact (flange/rail stiffness, usually < 0) "
        "(V-19); 0: held", size=_W),
    Var("y_ws_eval", "input", "m", 0.0, "optional: the wheelset lateral displacement at "
        "which the contact inputs were evaluated (the linearisation point of V-19); "
        "unconnected (omega_ws_eval = 0): the step's start state", size=_W),
    Var("vy_ws_eval", "input", "m/s", 0.0, "optional: the lateral velocity at which the "
        "contact inputs were evaluated (V-19)", size=_W),
    Var("dpsi_ws_eval", "input", "rad/s", 0.0, "optional: the yaw rate at which the "
        "contact inputs were evaluated (V-19)", size=_W),
    Var("omega_ws_eval", "input", "rad/s", 0.0, "optional: the spin at which the contact "
        "inputs were evaluated (V-19); 0 (no running wheelset has it): not connected",
        size=_W),
    # ---------------------------------------------------------------- outputs
    Var("s_station", "output", "m",
        description="along-track position of each station (wheelsets 1..4, truck 1, "
        "truck 2, carbody) (V-1)", size=_S),
    Var("V", "output", "m/s", description="forward speed (the parameter speed)"),
    Var("y_ws", "output", "m", description="wheelset lateral displacement from the "
        "centreline at its station", size=_W),
    Var("vy_ws", "output", "m/s", description="wheelset lateral velocity", size=_W),
    Var("psi_ws", "output", "rad", description="wheelset yaw from the local radial "
        "direction: the angle of attack (> 0: nose left)", size=_W),
    Var("dpsi_ws", "output", "rad/s", description="wheelset yaw rate (track frame)", size=_W),
    Var("omega_ws", "output", "rad/s", description="wheelset spin speed (V/r_o + deviation)",
        size=_W),
    Var("Q_L", "output", "N", description="track-normal load of the left wheel on its "
        "rail: static share + roll/lateral load transfer (V-20)", size=_W, depends_on=_GEOM),
    Var("Q_R", "output", "N", description="track-normal load of the right wheel on its "
        "rail (V-20)", size=_W, depends_on=_GEOM),
    Var("y_T", "output", "m", description="truck lateral displacement", size=_T),
    Var("vy_T", "output", "m/s", description="truck lateral velocity", size=_T),
    Var("psi_T", "output", "rad", description="truck yaw from the local tangent", size=_T),
    Var("dpsi_T", "output", "rad/s", description="truck yaw rate", size=_T),
    Var("y_c", "output", "m", description="carbody lateral displacement (centre of mass)"),
    Var("vy_c", "output", "m/s", description="carbody lateral velocity"),
    Var("psi_c", "output", "rad", description="carbody yaw from the local tangent"),
    Var("dpsi_c", "output", "rad/s", description="carbody yaw rate"),
    Var("phi_c", "output", "rad", description="carbody roll from the track plane (> 0: "
        "left side up)"),
    Var("dphi_c", "output", "rad/s", description="carbody roll rate"),
    Var("F_py", "output", "N", description="primary lateral force on each wheelset (V-5)",
        size=_W, depends_on=_GEOM),
    Var("M_pz", "output", "N.m", description="primary yaw moment on each wheelset (V-6)",
        size=_W, depends_on=_GEOM),
    Var("F_sy", "output", "N", description="secondary lateral force on the carbody at each "
        "truck (V-8)", size=_T, depends_on=_GEOM),
    Var("M_sx", "output", "N.m", description="secondary roll moment on the carbody at each "
        "truck (V-8)", size=_T, depends_on=_GEOM),
    Var("M_fz", "output", "N.m", description="yaw friction-damper moment on each truck "
        "(V-7)", size=_T, depends_on=_GEOM),
    Var("M_b2", "output", "N.m", description="interaxle bending moment on the trailing "
        "wheelset of each truck (leading: minus it) (V-9)", size=_T, depends_on=_GEOM),
    Var("F_s2", "output", "N", description="interaxle shear force on the trailing wheelset "
        "of each truck (leading: minus it) (V-9)", size=_T, depends_on=_GEOM),
    Var("gamma_b", "output", "rad", description="forced-steering yaw offset commanded by "
        "the linkage, in series with k_b2 (V-10); 0 for other trucks", size=_T,
        depends_on=_GEOM),
    Var("gamma_s", "output", "m", description="lateral steering offset in series with k_s2 "
        "(zero in this study, model.md §3.5)", size=_T),
    Var("w_rel_T", "output", "rad/s", description="truck yaw rate relative to the carbody "
        "(drives the friction damper, V-7)", size=_T, depends_on=_GEOM),
)
