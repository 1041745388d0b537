"""Variable table of WheelRail.fmu (docs/interfaces.md is generated from it; model.md §2).

The parameters are the rows of ``parameters.py``; the rail inputs start
at the rail rows' defaults (``common/rails.py``), the speed, spin and wheel loads
at the demo's operating point (``common/operating_point.py``).
"""

from __future__ import annotations

from ..common.operating_point import ROLLING_RADIUS, SPEED, STATIC_WHEEL_LOAD
from ..common.rails import C_RAIL, K_RAIL
from ..common.stations import N_WHEELSETS
from ..common.variables import Var
from .parameters import PARAMETERS

_W = N_WHEELSETS

INPUTS = ("V", "y_ws", "vy_ws", "psi_ws", "dpsi_ws", "omega_ws", "Q_L", "Q_R",
          "k_rail_L", "k_rail_R", "c_rail_L", "c_rail_R", "kappa_ws", "phi_se_ws",
          "y_irr_L", "y_irr_R", "v_irr_L", "v_irr_R")
_DEP = tuple(i for i in INPUTS if i != "phi_se_ws")


def _out(name: str, unit: str, desc: str, type_: str = "Real") -> Var:
    return Var(name, "output", unit, 0 if type_ == "Integer" else 0.0, desc, size=_W,
               type=type_, depends_on=_DEP)  # type: ignore[arg-type]


_PATCH_NAMES = (("L1", "left main (tread) patch"), ("L2", "left flange patch (two-point)"),
                ("R1", "right main (tread) patch"), ("R2", "right flange patch (two-point)"))


def _patch_outputs() -> list[Var]:
    rows = []
    for p, what in _PATCH_NAMES:
        rows += [
            _out(f"N_{p}", "N", f"normal force at the {what} (C-26..C-29)"),
            _out(f"xi_x_{p}", "1", f"longitudinal creepage at the {what} (C-17)"),
            _out(f"xi_y_{p}", "1", f"lateral creepage at the {what}, contact plane (C-18)"),
            _out(f"phi_{p}", "1/m", f"spin creepage at the {what} (C-19)"),
            _out(f"W_{p}", "J/m", f"contact work (wear index) at the {what}: its T-gamma, "
                 "creep force x creepage (C-34)"),
        ]
    return rows


VARIABLES: tuple[Var, ...] = (
    # ---------------------------------------------------------------- parameters
    *(p.var() for p in PARAMETERS),
    # ---------------------------------------------------------------- inputs
    Var("V", "input", "m/s", SPEED, "forward speed of the vehicle (>= 0)"),
    Var("y_ws", "input", "m", 0.0, "wheelset lateral displacement from the centreline",
        size=_W),
    Var("vy_ws", "input", "m/s", 0.0, "wheelset lateral velocity", size=_W),
    Var("psi_ws", "input", "rad", 0.0, "wheelset yaw from the local tangent", size=_W),
    Var("dpsi_ws", "input", "rad/s", 0.0, "wheelset yaw rate relative to the track frame",
        size=_W),
    Var("omega_ws", "input", "rad/s", SPEED / ROLLING_RADIUS,
        "wheelset spin speed about +y (> 0 rolling forward)", size=_W),
    Var("Q_L", "input", "N", STATIC_WHEEL_LOAD,
        "track-normal load of the left wheel on its rail (> 0)", size=_W),
    Var("Q_R", "input", "N", STATIC_WHEEL_LOAD,
        "track-normal load of the right wheel on its rail (> 0)", size=_W),
    Var("k_rail_L", "input", "N/m", K_RAIL.default,
        "lateral stiffness of the left rail", size=_W),
    Var("k_rail_R", "input", "N/m", K_RAIL.default,
        "lateral stiffness of the right rail", size=_W),
    Var("c_rail_L", "input", "N.s/m", C_RAIL.default,
        "lateral damping of the left rail", size=_W),
    Var("c_rail_R", "input", "N.s/m", C_RAIL.default,
        "lateral damping of the right rail", size=_W),
    Var("kappa_ws", "input", "1/m", 0.0, "track curvature at each wheelset", size=_W),
    Var("phi_se_ws", "input", "rad", 0.0,
        "superelevation at each wheelset (not used: loads are track-normal)", size=_W),
    Var("y_irr_L", "input", "m", 0.0, "unstrained (irregularity) position of the left rail; "
        "0 on smooth track (T-14, C-29)", size=_W),
    Var("y_irr_R", "input", "m", 0.0, "unstrained (irregularity) position of the right rail "
        "(T-14, C-29)", size=_W),
    Var("v_irr_L", "input", "m/s", 0.0, "rate of y_irr_L (C-29)", size=_W),
    Var("v_irr_R", "input", "m/s", 0.0, "rate of y_irr_R (C-29)", size=_W),
    # ---------------------------------------------------------------- outputs
    _out("Fy_ws", "N", "resultant lateral force of the rails on the wheelset, track frame "
         "(C-30)"),
    _out("Mz_ws", "N.m", "yaw moment of the contact forces about the wheelset centre (C-31)"),
    _out("Tspin_ws", "N.m", "torque of the creep forces about the axle (+y; > 0 accelerates "
         "the spin) (C-32)"),
    _out("F_rail_L", "N", "lateral force (+y) of the left wheel on its rail; in two-point "
         "contact the constrained-rail force k(y - y_fc) + c vy (C-29)"),
    _out("F_rail_R", "N", "lateral force (+y) of the right wheel on its rail (C-29)"),
    _out("Y_L", "N", "lateral force of the rail on the left wheel, positive toward the track "
         "centre (total between wheel and rail)"),
    _out("Y_R", "N", "lateral force of the rail on the right wheel, positive toward the "
         "track centre"),
    _out("LV_L", "1", "L/V of the left wheel: Y_L / Q_L"),
    _out("LV_R", "1", "L/V of the right wheel: Y_R / Q_R"),
    _out("nadal_L", "1", "Nadal's L/V limit at the steepest loaded left patch (C-35)"),
    _out("nadal_R", "1", "Nadal's L/V limit at the steepest loaded right patch (C-35)"),
    _out("delta_L", "rad", "contact angle of the left main patch"),
    _out("delta_R", "rad", "contact angle of the right main patch"),
    _out("r_L", "m", "rolling radius of the left main patch"),
    _out("r_R", "m", "rolling radius of the right main patch"),
    _out("dFy_dvy_ws", "N.s/m", "secant derivative of Fy_ws w.r.t. vy_ws: creep damping, "
         "-c_rail at a two-point wheel (C-36); for the Vehicle's linearly corrected hold"),
    _out("dFy_dy_ws", "N/m", "derivative of Fy_ws w.r.t. y_ws: -k_rail at a two-point wheel, "
         "else 0 (C-36)"),
    _out("dMz_ddpsi_ws", "N.m.s/rad", "secant derivative of Mz_ws w.r.t. dpsi_ws (C-36)"),
    _out("dTspin_domega_ws", "N.m.s/rad", "secant derivative of Tspin_ws w.r.t. omega_ws "
         "(C-36)"),
    *_patch_outputs(),
    _out("W_L", "J/m", "contact work of the left wheel (sum of its patches)"),
    _out("W_R", "J/m", "contact work of the right wheel (sum of its patches)"),
    # Hertz patch areas for the wear and RCF indices (model.md §2.6): W_<patch> is the
    # patch's T-gamma, A_<patch> the area the USFD wear function divides it by
    *(_out(f"A_{p}", "m2", f"Hertz contact area pi*a*b of the {what}; 0 without contact "
           "(C-13a)") for p, what in _PATCH_NAMES),
    # the wheelset state the contact outputs belong to (the Vehicle's linearisation point
    # of V-19 under any master), then the massless rails (this FMU's state, model.md §1.2)
    *(Var(f"{name}_eval", "output", unit, 0.0, f"{name} at which these outputs were "
          "evaluated (the input, echoed: V-19's linearisation point for the Vehicle)",
          size=_W, depends_on=(name,))
      for name, unit in (("y_ws", "m"), ("vy_ws", "m/s"), ("dpsi_ws", "rad/s"),
                         ("omega_ws", "rad/s"))),
    Var("y_rail_L", "output", "m", 0.0, "lateral displacement of the left rail under each "
        "wheelset: elastic part (state, T-8) plus y_irr_L (T-14)", size=_W,
        depends_on=("y_irr_L",)),
    Var("y_rail_R", "output", "m", 0.0, "lateral displacement of the right rail under each "
        "wheelset (T-8, T-14)", size=_W, depends_on=("y_irr_R",)),
    _out("v_rail_L", "m/s", "lateral velocity of the left rail: the massless rail's velocity "
         "solved with the contact force (T-17) plus v_irr_L"),
    _out("v_rail_R", "m/s", "lateral velocity of the right rail (T-17)"),
    _out("mode", "", "contact mode: 0 single-point both wheels, 1 two-point at the left "
         "wheel, 2 two-point at the right wheel", type_="Integer"),
    _out("derail", "", "0 ok, 1 L/V above Nadal's limit at a flange contact, 2 excursion "
         "outside the contact table (climbing or lost contact; table not extrapolated)",
         type_="Integer"),
)
