"""Linear stability on tangent track: linearisation, eigenvalues, critical speed (docs/model.md §5).

The linear system is the Jacobian of the reference solver's own right-hand side
(``reference_solver.ReferenceModel``: the pure model functions of the three FMU
folders, the massless-rail velocity loop solved at every evaluation), taken by
central finite differences about centred free rolling on tangent track:

- the track inputs are those of tangent track (zero curvature, cant and their
  rates) whatever the scenario's layout; the rails, the vehicle and the profile
  pair are the scenario's;
- creep is linear (Kalker's law without saturation): the friction coefficient of
  the contact is raised to ``LINEAR_MU``, so the cubic law's scale
  ``S(beta)/beta = 1 - beta/3 + ...`` differs from 1 by less than 1e-12 at the
  perturbations used; no drive torque (free rolling);
- the 8 massless rails are kept as first-order states (their velocity is the
  root of docs/model.md T-17), so the state is the reference solver's 42;
- the equilibrium is the centred state with each spin at the rolling speed of
  the centred contact and each rail spread by its wheel's normal force (Newton on
  those 12 states of the full right-hand side).

The yaw friction damper (V-7) is read two ways: ``damper_in_band`` (its viscous
band ``c_o``, which the small perturbations stay inside) and ``damper_removed``
(``c_o = T_o = 0``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from scipy import linalg, optimize

from railcosim.fmus.common import jit
from railcosim.fmus.common.units import MPH
from railcosim.fmus.vehicle.eom import N_STATIONS, VehicleInputs, initial_state
from railcosim.fmus.vehicle.layout import (
    COORDINATES,
    N_POS,
    N_STATES,
    N_TR,
    N_WS,
    RATES,
    STATE,
    X_OMEGA,
)
from railcosim.fmus.vehicle.parameter_set import VehicleParams

from .errors import StabilityError
from .inputs import ModelInputs
from .reference_solver import N_RAIL, N_X, RAILS, ReferenceModel

#: Friction coefficient that makes the creep law linear at small creepages.
LINEAR_MU = 1.0e12
#: Perturbation of each state class per unit ``eps`` (positions m or rad, rates
#: m/s or rad/s, spins rad/s, rails m); the default ``eps`` gives 1 µm, 1 µrad.
STATE_SCALE = np.concatenate([np.full(N_POS, 1.0), np.full(RATES.stop - RATES.start, 10.0),
                              np.full(N_WS, 10.0), np.full(N_RAIL, 0.1)])
DEFAULT_EPS = 1.0e-6
DAMPER_READINGS = ("damper_in_band", "damper_removed")
#: the body of a coordinate by the suffix of its name (``layout.COORDINATES``)
_BODY_OF_SUFFIX = {"_ws": "wheelset", "_T": "truck", "_c": "car body"}


def _body(name: str, i: int) -> str:
    body = next(b for suffix, b in _BODY_OF_SUFFIX.items() if name.endswith(suffix))
    return body if body == "car body" else f"{body} {i}"


#: Body of each position coordinate (kinetic-energy shares, in the order of the
#: positions q); the rails carry none (massless).
BODY_OF_STATE = tuple(_body(q, i) for q, _ in COORDINATES
                      for i in range(1, STATE[q].stop - STATE[q].start + 1))
BODIES = (*(f"wheelset {i}" for i in range(1, N_WS + 1)),
          *(f"truck {i}" for i in range(1, N_TR + 1)), "car body")


# ---------------------------------------------------------------------------- linear algebra
def jacobian(rhs: Callable[[np.ndarray], np.ndarray], x0: np.ndarray,
             steps: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian ``∂rhs/∂x`` at ``x0`` with per-state ``steps`` (§5.2)."""
    n = len(x0)
    J = np.empty((len(rhs(x0)), n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = steps[k]
        J[:, k] = (rhs(x0 + e) - rhs(x0 - e)) / (2.0 * steps[k])
    return J


def mass_weights(p: VehicleParams) -> np.ndarray:
    """Kinetic-energy weight of each body rate: the position rates (``layout.RATES``),
    then the spins (``layout.X_OMEGA``); the rails have none."""
    inertia = {"y_ws": p.m_w, "psi_ws": p.I_wz, "y_T": p.m_T, "psi_T": p.I_Tz, "y_c": p.m_c,
               "psi_c": p.I_cz, "phi_c": p.I_cx}
    pos = np.array([inertia[q] for q, _ in COORDINATES
                    for _ in range(STATE[q].stop - STATE[q].start)])
    return np.concatenate([pos, np.full(N_WS, p.I_wy)])


@dataclass(frozen=True)
class Mode:
    """One eigenvalue with its frequency, damping ratio and kinetic-energy shares."""

    eigenvalue: complex
    shares: dict[str, float]

    @property
    def frequency_Hz(self) -> float:
        return abs(self.eigenvalue.imag) / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> float:
        mag = abs(self.eigenvalue)
        return -self.eigenvalue.real / mag if mag > 0 else 0.0

    def label(self, n: int = 2) -> str:
        top = sorted(self.shares.items(), key=lambda kv: -kv[1])[:n]
        return " + ".join(f"{b} {s:.0%}" for b, s in top if s >= 0.05) or "rails/spin"


def kinetic_shares(vec: np.ndarray, weights: np.ndarray) -> dict[str, float]:
    """Each body's share of a mode's kinetic energy (§5.3): ``m_k |v̇_k|²`` summed per body."""
    rates = np.concatenate([vec[RATES], vec[X_OMEGA]])
    energy = weights * np.abs(rates) ** 2
    bodies = list(BODY_OF_STATE) + [f"wheelset {i}" for i in range(1, N_WS + 1)]
    total = float(energy.sum())
    out = {b: 0.0 for b in BODIES}
    if total <= 0.0:
        return out
    for b, e in zip(bodies, energy, strict=True):
        out[b] += float(e) / total
    return out


def modes_of(A: np.ndarray, weights: np.ndarray) -> list[Mode]:
    """Eigenvalues of ``A`` (one of each conjugate pair, Im >= 0), least damped first."""
    lam, vec = linalg.eig(A)
    keep = [i for i in range(len(lam)) if lam[i].imag >= -1e-9 * max(1.0, abs(lam[i]))]
    modes = [Mode(complex(lam[i]), kinetic_shares(vec[:, i], weights)) for i in keep]
    return sorted(modes, key=lambda m: -m.eigenvalue.real)


def _put(X: np.ndarray, idx: np.ndarray, values: np.ndarray) -> np.ndarray:
    Y = X.copy()
    Y[idx] = values
    return Y


# ---------------------------------------------------------------------------- the full model
class TangentModel(ReferenceModel):
    """The reference model with the track inputs of tangent track (speed settable).

    With numba available the contact is evaluated by WheelRail's compiled kernel
    (``compiled_contact.CompiledContact``, equal to ``evaluate_contact`` to 1e-11 of
    each output's range, docs/model.md §2.5), which makes a Jacobian about 5 times cheaper.
    """

    def __init__(self, inputs: ModelInputs) -> None:
        super().__init__(inputs)
        if jit.enabled():
            # deferred: numba (WheelRail's compiled contact kernel), only with the JIT on
            from railcosim.fmus.wheelrail.compiled_contact import CompiledContact

            self._compiled = CompiledContact(self.contact.table, self.contact.params, N_WS)
            self.evaluate_contact = self._compiled_contact

    def _compiled_contact(self, table: Any, params: Any, kin: Any, modes: np.ndarray,
                          check: bool = False) -> Any:
        cc = self._compiled
        cc.params = params
        res = cc.evaluate(kin, modes)
        # the result holds views of the kernel's buffers: copy what the caller keeps
        return replace(res, Fy_ws=res.Fy_ws.copy(), Mz_ws=res.Mz_ws.copy(),
                       Tspin_ws=res.Tspin_ws.copy(), F_rail_L=res.F_rail_L.copy(),
                       F_rail_R=res.F_rail_R.copy(), modes=res.modes.copy())

    def _inputs(self, t: float) -> VehicleInputs:
        z = np.zeros(N_STATIONS)
        return VehicleInputs(V=self.V, T_drive=self.T_drive, kappa=z, dkappa_ds=z.copy(),
                             phi_se=z.copy(), dphi_se_ds=z.copy())


@dataclass
class LinearModel:
    """A Jacobian ``A`` at speed ``V`` about the equilibrium ``x_eq`` and its modes."""

    V: float
    A: np.ndarray
    x_eq: np.ndarray
    residual: float
    modes: list[Mode]

    @property
    def least_damped(self) -> Mode:
        return self.modes[0]


class StabilityModel:
    """Linearise the scenario's vehicle on tangent track at any speed (§5).

    ``reading``: one of :data:`DAMPER_READINGS`; ``overrides``: vehicle parameters to
    change (SI, e.g. ``{"k_b2": ...}``) for the readings study.
    """

    def __init__(self, inputs: ModelInputs, reading: str = "damper_in_band",
                 overrides: dict[str, float] | None = None, linear_creep: bool = True,
                 eps: float = DEFAULT_EPS) -> None:
        if reading not in DAMPER_READINGS:
            raise StabilityError(f"damper reading {reading!r}; allowed: "
                                 + ", ".join(DAMPER_READINGS))
        self.model = TangentModel(inputs)
        self.model.T_drive = 0.0
        self.model.loop_atol = 1.0e-14
        self.mu = self.model.contact.params.mu  #: the scenario's friction coefficient
        if linear_creep:
            self.model.contact.params = replace(self.model.contact.params, mu=LINEAR_MU)
        p = self.model.p
        if overrides:
            p = p.with_values(**overrides)
        if reading == "damper_removed":
            p = p.with_values(c_o=0.0, T_o=0.0)
        self.model.p = p
        self.reading = reading
        self.eps = eps
        self.weights = mass_weights(p)
        self._modes0 = np.zeros(N_WS, dtype=np.int64)
        self._shape: np.ndarray | None = None

    @property
    def params(self) -> VehicleParams:
        return self.model.p

    def rhs(self, X: np.ndarray) -> np.ndarray:
        """The reference solver's ``dX/dt`` (42) on tangent track, modes held single-point."""
        return self.model.evaluate(0.0, X, self._modes0)[0]

    def equilibrium(self, V: float) -> tuple[np.ndarray, float]:
        """Centred free rolling at ``V`` (§5.1): each spin at the rolling speed of the
        centred contact (zero spin torque) and each rail at rest, spread by the lateral
        component of its wheel's normal force (``k y = F_rail``); Newton on those 12
        states, the others centred. Returns the state and the largest remaining
        ``|dX/dt|`` (SI)."""
        self.model.V = V
        X = np.zeros(N_X)
        X[:N_STATES] = initial_state(self.params, V)
        free = np.r_[X_OMEGA, RAILS]
        if self._shape is not None:  # the rails' spread is independent of V, the spins ∝ V
            X[X_OMEGA] = V * self._shape[:N_WS]
            X[RAILS] = self._shape[N_WS:]
        steps = self.eps * STATE_SCALE
        for _ in range(6):
            f = self.rhs(X)[free]
            if np.max(np.abs(f)) < 1e-11:
                break
            J = jacobian(lambda z: self.rhs(_put(X, free, z))[free], X[free], steps[free])
            X[free] -= np.linalg.solve(J, f)
        self._shape = np.concatenate([X[X_OMEGA] / V, X[RAILS]])
        return X, float(np.max(np.abs(self.rhs(X))))

    def linearise(self, V: float) -> LinearModel:
        x_eq, res = self.equilibrium(V)
        A = jacobian(self.rhs, x_eq, self.eps * STATE_SCALE)
        return LinearModel(V=V, A=A, x_eq=x_eq, residual=res, modes=modes_of(A, self.weights))


# ---------------------------------------------------------------------------- critical speed
@dataclass
class SpeedScan:
    """Eigen-analysis over speeds and the critical speed found in the range (§5.4)."""

    reading: str
    speeds: list[float]
    results: list[LinearModel]
    critical_speed: float | None = None
    critical_mode: Mode | None = None
    unstable_everywhere: bool = False
    notes: list[str] = field(default_factory=list)

    def growth(self) -> np.ndarray:
        return np.array([r.least_damped.eigenvalue.real for r in self.results])


def growth_rate(lm: LinearModel) -> float:
    """Largest real part of the oscillatory or real modes: the stability margin [1/s]."""
    return lm.least_damped.eigenvalue.real


def scan(linearise: Callable[[float], LinearModel], speeds: Sequence[float], reading: str,
         xtol: float = 0.01) -> SpeedScan:
    """Eigenvalues at each speed; the first speed where the largest real part becomes
    positive, bracketed on the grid and refined by Brent's method to ``xtol`` [m/s]."""
    speeds = [float(v) for v in speeds]
    if not speeds or any(not (math.isfinite(v) and v > 0) for v in speeds):
        raise StabilityError(f"speeds {speeds!r}: need at least one speed, all > 0 m/s")
    results = [linearise(v) for v in speeds]
    out = SpeedScan(reading=reading, speeds=speeds, results=results)
    g = out.growth()
    if g[0] > 0:
        out.unstable_everywhere = bool(np.all(g > 0))
        out.notes.append(f"unstable already at the lowest speed {speeds[0]:.3f} m/s "
                         f"(growth rate {g[0]:+.4g} 1/s, {results[0].least_damped.label()})")
        return out
    for i in range(1, len(speeds)):
        if g[i] > 0 >= g[i - 1]:
            def f(v: float) -> float:
                return growth_rate(linearise(v))
            vc = float(optimize.brentq(f, speeds[i - 1], speeds[i], xtol=xtol))
            out.critical_speed = vc
            out.critical_mode = linearise(vc).least_damped
            return out
    return out


def speed_grid(v_lo: float, v_hi: float, n: int) -> np.ndarray:
    """``n`` speeds from ``v_lo`` to ``v_hi`` [m/s], checked (§5.4)."""
    if not (math.isfinite(v_lo) and math.isfinite(v_hi)) or v_lo <= 0 or v_hi <= 0:
        raise StabilityError(f"speed range {v_lo!r} .. {v_hi!r} m/s: both ends must be > 0")
    if v_hi <= v_lo:
        raise StabilityError(f"speed range {v_lo:g} .. {v_hi:g} m/s is empty: "
                             "the upper end must exceed the lower")
    if n < 2:
        raise StabilityError(f"{n} speeds: need at least 2 to bracket a critical speed")
    return np.linspace(v_lo, v_hi, n)


def scan_to_json(sc: SpeedScan, all_modes: int = 12) -> dict[str, Any]:
    """The JSON form of a scan: critical speed and frequency, eigenvalues per speed."""
    cm = sc.critical_mode
    return {
        "critical_speed_m_s": sc.critical_speed,
        "critical_speed_mph": None if sc.critical_speed is None
        else sc.critical_speed / MPH,
        "frequency_Hz": None if cm is None else cm.frequency_Hz,
        "critical_mode": None if cm is None else cm.label(3),
        "critical_mode_shares": None if cm is None else cm.shares,
        "unstable_at_every_speed": sc.unstable_everywhere,
        "notes": sc.notes,
        "speeds": [
            {"speed_m_s": r.V, "equilibrium_residual": r.residual,
             "eigenvalues": [{"re": m.eigenvalue.real, "im": m.eigenvalue.imag,
                              "frequency_Hz": m.frequency_Hz,
                              "damping_ratio": m.damping_ratio, "mode": m.label(3)}
                             for m in r.modes[:all_modes]]}
            for r in sc.results],
    }
