"""The default wiring of the three FMUs (the 42-state curve-entry system).

Names are base names of variable-table rows; vector rows are connected element
by element (``y_ws[1] -> y_ws[1]`` ...). Sizes: 4 wheelsets, 8 wheels (``_L``/``_R``
per wheelset), 7 stations (wheelsets 1..4, truck 1, truck 2, carbody).
See docs/model.md §0 for frames and signs and docs/interfaces.md for units.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Connection:
    """``source.output -> target.input`` for a whole table row."""

    source: str  # role: "track" | "wheelrail" | "vehicle"
    output: str
    target: str
    input: str
    #: an optional connection is made only when both FMUs have the rows (a swapped-in
    #: FMU without them still passes the interface check)
    optional: bool = False


def _same(source: str, target: str, names: tuple[str, ...],
          optional: bool = False) -> list[Connection]:
    return [Connection(source, n, target, n, optional) for n in names]


#: Vehicle -> Track: along-track position of each station [m].
#: Track -> Vehicle: local geometry at each station.
#: Vehicle -> WheelRail: wheelset kinematics and wheel loads.
#: Track -> WheelRail: the rails' local stiffness and damping; geometry at the
#:   wheelset stations (stations 1..4 of the track outputs).
#: WheelRail -> Vehicle: resultant forces on each wheelset.
#: The massless rails are WheelRail's own state (docs/model.md §1.2, §4.1): no connection
#: closes an algebraic loop (the rail velocity depends on the rail force, which
#: depends on the rail velocity, inside one FMU).
DEFAULT_CONNECTIONS: tuple[Connection, ...] = tuple(
    _same("vehicle", "track", ("s_station",))
    + _same("track", "vehicle", ("kappa", "dkappa_ds", "phi_se", "dphi_se_ds"))
    + _same(
        "vehicle",
        "wheelrail",
        ("V", "y_ws", "vy_ws", "psi_ws", "dpsi_ws", "omega_ws", "Q_L", "Q_R"),
    )
    + _same("track", "wheelrail", ("k_rail_L", "k_rail_R", "c_rail_L", "c_rail_R"))
    + [
        Connection("track", "kappa", "wheelrail", "kappa_ws"),
        Connection("track", "phi_se", "wheelrail", "phi_se_ws"),
    ]
    + _same("wheelrail", "vehicle", ("Fy_ws", "Mz_ws", "Tspin_ws"))
    # secant derivatives of the contact resultants w.r.t. the wheelset's own state:
    # the Vehicle holds F + dF/dx (x - x_ref) over the step (docs/model.md C-36, V-19)
    + _same("wheelrail", "vehicle",
            ("dFy_dvy_ws", "dFy_dy_ws", "dMz_ddpsi_ws", "dTspin_domega_ws"), optional=True)
    # ... and the wheelset state they were evaluated at (the linearisation point x_ref):
    # a master that transfers one step late (Jacobi) hands the Vehicle forces of the
    # previous state, which V-19 then expands about that state, not the step's start
    + _same("wheelrail", "vehicle", ("y_ws_eval", "vy_ws_eval", "dpsi_ws_eval",
                                     "omega_ws_eval"), optional=True)
    # an irregular track's unstrained rail positions (T-14, T-15, C-29); absent on the
    # smooth track
    + _same("track", "wheelrail", ("y_irr_L", "y_irr_R", "v_irr_L", "v_irr_R"), optional=True)
)
