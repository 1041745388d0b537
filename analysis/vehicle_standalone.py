"""Stand-alone driver of the vehicle model for analysis, benchmarks and tests (model.md §3.9).

Not used by the FMU. It closes the loop with a *linear* wheel/rail stand-in (Kalker
linear creep, constant coefficients, no gravitational stiffness, no flange) and a
linear-ramp spiral, exchanging inputs once per communication step exactly as a
co-simulation master does (inputs held over the step). The contact derivatives are
passed as the optional rate-correction inputs (V-19), so the stiff spin-creep mode
is integrated inside the vehicle's RK4 sub-steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railcosim.fmus.vehicle.eom import VehicleInputs, initial_state, station_positions
from railcosim.fmus.vehicle.integrator import rk4_advance
from railcosim.fmus.vehicle.layout import N_WS, ST_WS, STATE
from railcosim.fmus.vehicle.parameter_set import G0, VehicleParams

_Y, _PSI, _VY, _DPSI, _OMEGA = (STATE[n] for n in ("y_ws", "psi_ws", "vy_ws", "dpsi_ws",
                                                   "omega_ws"))


@dataclass(frozen=True)
class LinearContact:
    """Linear creep stand-in for the contact FMU (model.md §3.9).

    f11, f22 : longitudinal and lateral creep coefficients per wheel [N]
    conicity : effective conicity lambda [-]
    """

    f11: float = 8.0e6
    f22: float = 8.0e6
    conicity: float = 0.05

    def forces(self, x: np.ndarray, kappa_w: np.ndarray, p: VehicleParams, V: float):
        """Fy, Mz, Tspin on each wheelset and their rate derivatives (model.md §3.9)."""
        y, psi, vy, dpsi, om = x[_Y], x[_PSI], x[_VY], x[_DPSI], x[_OMEGA]
        a, r0 = p.a, p.r_o
        Fy = -2.0 * self.f22 * (vy / V - psi)
        Mz = -2.0 * self.f11 * a * (self.conicity * y / r0 + a * kappa_w + a * dpsi / V)
        Ts = -2.0 * self.f11 * r0 * r0 * (om - V / r0) / V
        J = (np.full(N_WS, -2.0 * self.f22 / V), np.full(N_WS, -2.0 * self.f11 * a * a / V),
             np.full(N_WS, -2.0 * self.f11 * r0 * r0 / V))
        return Fy, Mz, Ts, J


@dataclass(frozen=True)
class RampSpiral:
    """Tangent, then curvature and cant rising linearly over ``length`` to a curve.

    start [m], length [m], radius [m], cant angle in the curve ``phi_c`` [rad]
    (sign of the curvature: ``hand`` = +1 left, -1 right).
    """

    start: float = 2.0
    length: float = 45.72
    radius: float = 175.26
    phi_c: float = 0.0
    hand: float = 1.0

    def at(self, s: np.ndarray):
        u = np.clip((s - self.start) / self.length, 0.0, 1.0)
        inside = ((s > self.start) & (s < self.start + self.length)).astype(float)
        k = self.hand * u / self.radius
        dk = self.hand * inside / (self.radius * self.length)
        return k, dk, self.hand * u * self.phi_c, self.hand * inside * self.phi_c / self.length


def balance_cant(V: float, radius: float) -> float:
    """Cant angle of balance, tan(phi) = V^2/(g R) [rad]."""
    return float(np.arctan(V * V / (G0 * radius)))


def run(p: VehicleParams, V: float, t_end: float, *, h: float = 5.0e-4,
        h_sub: float = 1.0e-4, track: RampSpiral | None = None,
        contact: LinearContact | None = None, T_drive: float = 0.0,
        record: tuple[int, ...] = ()) -> tuple[np.ndarray, np.ndarray]:
    """Co-simulate vehicle + linear contact + track; returns (times, recorded states)."""
    track = track or RampSpiral()
    contact = contact or LinearContact()
    x = initial_state(p, V)
    n = int(round(t_end / h))
    out = np.empty((n + 1, len(record)))
    out[0] = x[list(record)]
    for k in range(n):
        t = k * h
        s = station_positions(p, V * t)
        kap, dkap, ph, dph = track.at(s)
        Fy, Mz, Ts, J = contact.forces(x, kap[ST_WS], p, V)
        u = VehicleInputs(V=V, T_drive=T_drive, Fy=Fy, Mz=Mz, Tspin=Ts, kappa=kap,
                          dkappa_ds=dkap, phi_se=ph, dphi_se_ds=dph, dFy_dvy=J[0],
                          dMz_ddpsi=J[1], dTspin_domega=J[2], vy_ref=x[_VY].copy(),
                          dpsi_ref=x[_DPSI].copy(), omega_ref=x[_OMEGA].copy())
        x = rk4_advance(x, t, h, h_sub, u, p)
        out[k + 1] = x[list(record)]
    return np.arange(n + 1) * h, out
