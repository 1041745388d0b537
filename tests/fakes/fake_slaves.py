"""Fake Vehicle and WheelRail slaves with a known contact-mode switching instant.

Bundled into tiny FMUs by ``fake_fmus.py`` (package ``railcosim_fakes_fmu``).
The fake vehicle moves every wheelset laterally at a constant rate
(``y_ws[i] = y_rate * (t - (i-1)*delay)`` for ``t > (i-1)*delay``), so wheelset
``i`` reaches the flange clearance ``y_fc`` of the fake contact at
``t_i = (i-1)*delay + y_fc/|y_rate|``. Its yaw integrates the lateral force it
receives, so results depend on the coupling and on the step sequence.
"""

from __future__ import annotations

import numpy as np

from ..common.slave_base import FmuInputError, ModelSlave
from ..common.variables import Var

W, S = 4, 7
_B, _LS = 1.143, 7.239
OFFSETS = np.array([0.0, 2 * _B, 2 * _LS, 2 * _LS + 2 * _B, _B, 2 * _LS + _B, _LS])

VEHICLE_VARS = (
    Var("speed", "parameter", "m/s", 13.716, "speed"),
    Var("s0", "parameter", "m", 50.0, "position of the leading wheelset at t = 0"),
    Var("y_rate", "parameter", "m/s", -0.1, "lateral rate of every wheelset"),
    Var("delay", "parameter", "s", 0.05, "delay between wheelsets"),
    Var("fail_time", "parameter", "s", 0.0, "raise in do_step once t passes this (0: never)"),
    Var("truck_design", "parameter", type="String", start="conventional", description="truck"),
    Var("profile", "parameter", type="String", start="new_aar", description="profile"),
    Var("axle_torque", "parameter", "N.m", 0.0, "drive torque"),
    Var("kappa", "input", "1/m", 0.0, "curvature", size=S),
    Var("dkappa_ds", "input", "1/m2", 0.0, "curvature rate", size=S),
    Var("phi_se", "input", "rad", 0.0, "cant", size=S),
    Var("dphi_se_ds", "input", "rad/m", 0.0, "cant rate", size=S),
    Var("Fy_ws", "input", "N", 0.0, "lateral force", size=W),
    Var("Mz_ws", "input", "N.m", 0.0, "yaw moment", size=W),
    Var("Tspin_ws", "input", "N.m", 0.0, "spin torque", size=W),
    Var("dFy_dvy_ws", "input", "N.s/m", 0.0, "contact derivative", size=W),
    Var("dMz_ddpsi_ws", "input", "N.m.s/rad", 0.0, "contact derivative", size=W),
    Var("dTspin_domega_ws", "input", "N.m.s/rad", 0.0, "contact derivative", size=W),
    Var("dFy_dy_ws", "input", "N/m", 0.0, "contact derivative", size=W),
    Var("s_station", "output", "m", description="station positions", size=S),
    Var("V", "output", "m/s", description="speed"),
    Var("y_ws", "output", "m", description="wheelset lateral", size=W),
    Var("vy_ws", "output", "m/s", description="wheelset lateral velocity", size=W),
    Var("psi_ws", "output", "rad", description="wheelset yaw", size=W),
    Var("dpsi_ws", "output", "rad/s", description="wheelset yaw rate", size=W),
    Var("omega_ws", "output", "rad/s", description="spin", size=W),
    Var("Q_L", "output", "N", description="left wheel load", size=W),
    Var("Q_R", "output", "N", description="right wheel load", size=W),
    Var("t_internal", "output", "s", description="the vehicle's own clock"),
)

WHEELRAIL_VARS = (
    Var("y_fc", "parameter", "m", 0.008128, "flange clearance"),
    Var("k_c", "parameter", "N/m", 1.0e6, "contact stiffness"),
    Var("profile_pair", "parameter", type="String", start="new_aar",
        description="profile"),
    Var("mu", "parameter", "1", 0.3, "friction coefficient"),
    Var("c_creep", "parameter", "N.s/m", 0.0,
        "creep damping against the rail velocity: F_rail += c_creep (vy - v_rail)"),
    Var("c_fy", "parameter", "N.s/m", 0.0, "lateral creep damping: Fy -= c_fy vy"),
    Var("c_t", "parameter", "N.m.s/rad", 0.0, "spin creep damping: Tspin -= c_t omega"),
    *(Var(n, "input", u, 0.0, n, size=W) for n, u in (
        ("y_ws", "m"), ("vy_ws", "m/s"), ("psi_ws", "rad"), ("dpsi_ws", "rad/s"),
        ("omega_ws", "rad/s"), ("Q_L", "N"), ("Q_R", "N"), ("v_rail_L", "m/s"),
        ("v_rail_R", "m/s"), ("k_rail_L", "N/m"), ("k_rail_R", "N/m"), ("c_rail_L", "N.s/m"),
        ("c_rail_R", "N.s/m"), ("kappa_ws", "1/m"), ("phi_se_ws", "rad"))),
    Var("V", "input", "m/s", 0.0, "speed"),
)
_WR_INPUTS = tuple(v.name for v in WHEELRAIL_VARS if v.causality == "input")
WHEELRAIL_VARS = WHEELRAIL_VARS + (
    Var("Fy_ws", "output", "N", description="lateral force", size=W, depends_on=_WR_INPUTS),
    Var("Mz_ws", "output", "N.m", description="yaw moment", size=W, depends_on=_WR_INPUTS),
    Var("Tspin_ws", "output", "N.m", description="spin torque", size=W, depends_on=_WR_INPUTS),
    Var("F_rail_L", "output", "N", description="force on left rail", size=W,
        depends_on=_WR_INPUTS),
    Var("F_rail_R", "output", "N", description="force on right rail", size=W,
        depends_on=_WR_INPUTS),
    Var("work_L", "output", "J/m", description="contact work left", size=W,
        depends_on=_WR_INPUTS),
    Var("work_R", "output", "J/m", description="contact work right", size=W,
        depends_on=_WR_INPUTS),
    Var("mode", "output", type="Integer", start=0, description="contact mode", size=W,
        depends_on=_WR_INPUTS),
    Var("v_rail_seen_R", "output", "m/s", description="the v_rail_R input (echo)", size=W,
        depends_on=_WR_INPUTS),
    Var("dFy_dvy_ws", "output", "N.s/m", description="exact derivative", size=W,
        depends_on=_WR_INPUTS),
    Var("dFy_dy_ws", "output", "N/m", description="exact derivative", size=W,
        depends_on=_WR_INPUTS),
    Var("dMz_ddpsi_ws", "output", "N.m.s/rad", description="exact derivative", size=W,
        depends_on=_WR_INPUTS),
    Var("dTspin_domega_ws", "output", "N.m.s/rad", description="exact derivative", size=W,
        depends_on=_WR_INPUTS),
)


class FakeVehicleSlave(ModelSlave):
    """Closed-form lateral motion; yaw integrates the lateral force."""

    VARIABLES = VEHICLE_VARS

    def configure(self) -> None:
        self.t = 0.0
        self.p = np.zeros(W)

    def step(self, t: float, h: float) -> None:
        fail = float(self.v["fail_time"])
        if fail > 0.0 and t + h > fail:
            raise FmuInputError(f"fake failure: t + h = {t + h} s passes fail_time = {fail} s")
        self.p = self.p + self.v["Fy_ws"] * h
        self.t = t + h

    def update_outputs(self) -> None:
        v, t = self.v, self.t
        v["V"][...] = v["speed"]
        v["s_station"][...] = float(v["s0"]) + float(v["speed"]) * t - OFFSETS
        start = np.arange(W) * float(v["delay"])
        moving = t > start
        v["y_ws"][...] = np.where(moving, float(v["y_rate"]) * (t - start), 0.0)
        v["vy_ws"][...] = np.where(moving, float(v["y_rate"]), 0.0)
        v["psi_ws"][...] = 1e-9 * self.p
        v["dpsi_ws"][...] = 1e-9 * v["Fy_ws"]
        v["omega_ws"][...] = float(v["speed"]) / 0.3556
        v["Q_L"][...] = 5.0e4
        v["Q_R"][...] = 5.0e4
        v["t_internal"][...] = t

    def model_state(self) -> dict:
        return {"t": self.t, "p": self.p}

    def restore_model_state(self, state: dict) -> None:
        self.t, self.p = state["t"], state["p"]


#: A vehicle whose wheel loads depend on the contact forces at the same instant (as an
#: FMU that declares no output dependencies does, FMI 2.0's "all inputs"): with the
#: default wiring it closes the algebraic loop vehicle.Q -> wheelrail -> vehicle.Fy.
LOOP_VEHICLE_VARS = tuple(
    Var(v.name, v.causality, v.unit, v.start, v.description, size=v.size,
        depends_on=("Fy_ws",)) if v.name in ("Q_L", "Q_R") else v for v in VEHICLE_VARS)


class FakeLoopVehicleSlave(FakeVehicleSlave):
    """:class:`FakeVehicleSlave` declaring its wheel loads to depend on ``Fy_ws``."""

    VARIABLES = LOOP_VEHICLE_VARS


class FakeWheelRailSlave(ModelSlave):
    """Mode 2 (two-point at the right wheel) once y_ws <= -y_fc, 1 once y_ws >= y_fc."""

    VARIABLES = WHEELRAIL_VARS

    def update_outputs(self) -> None:
        v = self.v
        y, fc, k = v["y_ws"], float(v["y_fc"]), float(v["k_c"])
        v["mode"][...] = np.where(y <= -fc, 2, np.where(y >= fc, 1, 0))
        excess_r = np.minimum(y + fc, 0.0)
        excess_l = np.maximum(y - fc, 0.0)
        v["Fy_ws"][...] = -k * y - 100.0 * k * (excess_r + excess_l) - v["c_fy"] * v["vy_ws"]
        v["Mz_ws"][...] = -1.0e3 * v["psi_ws"]
        v["Tspin_ws"][...] = -v["c_t"] * v["omega_ws"]
        c = float(v["c_creep"])
        v["F_rail_R"][...] = (0.5 * k * y + 100.0 * k * excess_r
                              + c * (v["vy_ws"] - v["v_rail_R"]))
        v["F_rail_L"][...] = (0.5 * k * y + 100.0 * k * excess_l
                              + c * (v["vy_ws"] - v["v_rail_L"]))
        v["v_rail_seen_R"][...] = v["v_rail_R"]
        flange = (y <= -fc) | (y >= fc)
        v["dFy_dvy_ws"][...] = -float(v["c_fy"])
        v["dFy_dy_ws"][...] = np.where(flange, -101.0 * k, -k)
        v["dMz_ddpsi_ws"][...] = 0.0
        v["dTspin_domega_ws"][...] = -float(v["c_t"])
        v["work_R"][...] = 1e-3 * np.abs(v["F_rail_R"])
        v["work_L"][...] = 1e-3 * np.abs(v["F_rail_L"])
