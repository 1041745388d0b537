"""In-process reference solver: the same model functions as one 42-state ODE (model.md §4.3).

No FMI: the pure model modules of the three FMU folders are called directly.
The parameters are read by the functions the FMUs' ``configure`` calls (the
parameter tables and ``layout_from_values``, ``vehicle_from_values``,
``contact_from_values``), so the reference reads a scenario exactly as the FMUs do.

State ``X`` (42): the Vehicle's 34 body states (``eom.STATE_NAMES``)
followed by the 8 rail displacements (left rails of wheelsets 1..4, then right).
At every evaluation of ``dX/dt``:

1. stations and track geometry at ``t`` (T-6); wheel loads from the state (V-20);
2. the massless rails' velocities solve ``c v + k y = F_rail(v)`` (T-17) with the
   contact forces, by the same per-rail Newton-secant iteration WheelRail.fmu
   runs (``rails.solve_rail_velocity``), started from the previous
   solution;
3. contact forces (C-26..C-33) from the committed modes of the step's start as
   the consistency procedure's previous modes, vehicle accelerations
   (V-15..V-18) with those forces applied exactly (no hold, no derivatives).

Integration: classical RK4 at a fixed step ``h`` (default 0.25 ms: below the
viscous band's RK4 limit of 0.35 ms, V-22, and the spin-creep limit of about
0.55 ms), the step's starting modes committed over the step. After each step
the consistency procedure is evaluated at the new state; if any wheelset's mode
changed, the step is re-taken in halves until the switch is bracketed within
``tolerance`` (a located event), the integration goes to the right end of the
bracket, and the new modes are committed there. (A stage state that crosses the
flange clearance inside a rejected step can see the new mode; the bisection
keeps such stages within the tolerance of the switch.)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from railcosim.fmus.buildtools.registry import spec
from railcosim.fmus.common.parameters import Param, check, defaults
from railcosim.fmus.runtime.kernel_cache import cache_root
from railcosim.fmus.track.geometry import layout_from_values
from railcosim.fmus.track.parameters import PARAMETERS as TRACK_PARAMETERS
from railcosim.fmus.vehicle.eom import (
    VehicleInputs,
    check_state,
    derivatives,
    initial_state,
    station_positions,
    wheel_loads,
)
from railcosim.fmus.vehicle.layout import N_STATES, N_WS, Q_FC, Q_PC, Q_YC, STATE, X_OMEGA
from railcosim.fmus.vehicle.parameters import PARAMETERS as VEHICLE_PARAMETERS
from railcosim.fmus.vehicle.parameters import vehicle_from_values
from railcosim.fmus.wheelrail.contact_procedure import Kinematics, evaluate_contact
from railcosim.fmus.wheelrail.geometry_table import DATA_DIR
from railcosim.fmus.wheelrail.parameters import PARAMETERS as WHEELRAIL_PARAMETERS
from railcosim.fmus.wheelrail.parameters import contact_from_values
from railcosim.fmus.wheelrail.rails import solve_rails

from .errors import ReferenceInputError
from .inputs import ModelInputs

REPO_ROOT = Path(__file__).resolve().parents[2]

N_RAIL = 2 * N_WS
N_X = N_STATES + N_RAIL
#: the rail displacements in ``X``: the left rails of wheelsets 1..4, then the right
RAIL_L = slice(N_STATES, N_STATES + N_WS)
RAIL_R = slice(N_STATES + N_WS, N_X)
RAILS = slice(N_STATES, N_X)


def _cached_table(params: Mapping[str, Any]) -> dict[str, Any]:
    """``params`` with ``table_file`` set to a cached built-in contact table.

    The repository holds no generated tables (the FMU build makes them); the
    reference computes a built-in pair once per source version into
    ``build/cache/<runtime package>/<pair>.csv`` of the checkout (installed: the per-user
    cache's ``tables/``) (the same preprocessor and grid as
    the FMU's prebuild, so both use identical tables).
    """
    # deferred: the build tools (fmu_build, 0.14-0.31 s cumulative at load 6) and scipy (the
    # profile preprocessor), only for a built-in pair without a table file
    from railcosim.fmus.buildtools.fmu_build import runtime_package
    from railcosim.fmus.wheelrail.preprocessing.prebuild import builtin_table  # deferred: as above

    params = dict(params)
    if params.get("table_file"):
        return params
    pair = str(params.get("profile_pair", "new_aar"))
    # a checkout's build/cache; an installed railcosim's per-user cache (site-packages
    # is no place for generated files)
    base = (REPO_ROOT / "build" / "cache" if (REPO_ROOT / "pyproject.toml").is_file()
            else cache_root() / "tables")
    cache = base / runtime_package(spec("WheelRail"))
    path = cache / f"{pair}.csv"
    if not path.is_file():
        cache.mkdir(parents=True, exist_ok=True)
        builtin_table(pair).write_csv(path)  # atomic: the metadata JSON, then the CSV
    params["table_file"] = str(path)
    return params


def _values(name: str, table: tuple[Param, ...], params: Mapping[str, Any]) -> dict[str, Any]:
    """Every parameter of a role's table: ``params`` over the defaults, checked."""
    values = defaults(table)
    for key, value in params.items():
        if key not in values:
            raise ReferenceInputError(f"reference solver: {name} has no parameter {key!r}")
        values[key] = value
    return values


@dataclass(frozen=True)
class ReferenceParams:
    """Step ``h`` [s], switch ``tolerance`` [s], rail-velocity loop tolerance [m/s]."""

    h: float = 2.5e-4
    tolerance: float = 1.0e-6
    loop_atol: float = 1.0e-7
    loop_max_iterations: int = 30
    record_every: int = 10


@dataclass
class ReferenceResult:
    """Time histories (``t_s`` and named arrays) and statistics of a reference run."""

    columns: dict[str, np.ndarray]
    mode_changes: list[tuple[float, int, int, int]] = field(default_factory=list)
    steps: int = 0
    rhs_evaluations: int = 0
    loop_iterations: int = 0
    wall_time_s: float = 0.0


class ReferenceModel:
    """The 42-state curve-entry system assembled from the pure model functions."""

    def __init__(self, inputs: ModelInputs) -> None:
        track = _values("track", TRACK_PARAMETERS, inputs.track)
        check(TRACK_PARAMETERS, track)
        self.layout = layout_from_values(track)
        self.k = np.full(N_RAIL, float(track["k_rail"]))  # [L1..L4, R1..R4]
        self.c = np.full(N_RAIL, float(track["c_rail"]))
        vehicle = vehicle_from_values(_values("vehicle", VEHICLE_PARAMETERS, inputs.vehicle))
        self.contact = contact_from_values(
            _values("wheelrail", WHEELRAIL_PARAMETERS, _cached_table(inputs.wheelrail)),
            DATA_DIR)
        self.p = vehicle.params
        self.V = vehicle.speed
        self.s0 = vehicle.s0
        self.T_drive = vehicle.axle_torque
        self.v_rail = np.zeros(N_RAIL)  # last rail-velocity solution (warm start)
        self.rail_slope = np.zeros(N_RAIL)  # and its secant slopes dF/dv
        self.loop_atol = 1.0e-7  # [m/s]: a creep-force error below 0.1 N
        self._last: tuple[float, bytes, bytes, Any] | None = None
        self.loop_max_iterations = 30
        self.loop_iterations = 0
        self.evaluations = 0
        self.evaluate_contact = evaluate_contact  # a subclass may swap in the compiled kernel

    def initial_state(self) -> np.ndarray:
        X = np.zeros(N_X)
        X[:N_STATES] = initial_state(self.p, self.V)
        return X

    # ------------------------------------------------------------------ one evaluation
    def _inputs(self, t: float) -> VehicleInputs:
        s = station_positions(self.p, self.s0 + self.V * t)
        g = self.layout.geometry(s)
        return VehicleInputs(V=self.V, T_drive=self.T_drive, kappa=g["kappa"],
                             dkappa_ds=g["dkappa_ds"], phi_se=g["phi_se"],
                             dphi_se_ds=g["dphi_se_ds"])

    def _kinematics(self, x: np.ndarray, y_rail: np.ndarray, v_rail: np.ndarray,
                    Q: tuple[np.ndarray, np.ndarray], kappa: np.ndarray) -> Kinematics:
        w = N_WS
        return Kinematics(
            V=np.full(w, self.V), y=x[STATE["y_ws"]], vy=x[STATE["vy_ws"]],
            psi=x[STATE["psi_ws"]], dpsi=x[STATE["dpsi_ws"]], omega=x[X_OMEGA], Q_L=Q[0],
            Q_R=Q[1], y_rail_L=y_rail[:w], y_rail_R=y_rail[w:],
            v_rail_L=v_rail[:w], v_rail_R=v_rail[w:], k_rail_L=self.k[:w],
            k_rail_R=self.k[w:], c_rail_L=self.c[:w], c_rail_R=self.c[w:],
            kappa=kappa[:w])

    def _force(self, res: Any) -> np.ndarray:
        return np.concatenate([res.F_rail_L, res.F_rail_R])

    def evaluate(self, t: float, X: np.ndarray, modes: np.ndarray) -> tuple[np.ndarray, Any]:
        """``dX/dt`` and the contact result at ``(t, X)`` with the modes held (cached)."""
        key = (t, X.tobytes(), np.asarray(modes).tobytes())
        if self._last is not None and self._last[:3] == key:
            return self._last[3]
        out = self._evaluate(t, X, modes)
        self._last = (*key, out)
        return out

    def _evaluate(self, t: float, X: np.ndarray, modes: np.ndarray) -> tuple[np.ndarray, Any]:
        x, y_rail = X[:N_STATES], X[RAILS]
        u = self._inputs(t)
        Q = wheel_loads(x, u, self.p)
        table, cparams = self.contact.table, self.contact.params

        def contact(v: np.ndarray) -> tuple[Any, np.ndarray]:
            self.evaluations += 1
            res = self.evaluate_contact(table, cparams,
                                        self._kinematics(x, y_rail, v, Q, u.kappa),
                                        modes, check=False)
            return res, self._force(res)

        # (T-17) the massless rails with the contact: c v + k y = F(v), per rail, started
        # from the previous solution (warm start)
        res, _, sol = solve_rails(contact, y_rail, self.k, self.c, self.v_rail,
                                  self.rail_slope, atol=self.loop_atol,
                                  max_iterations=self.loop_max_iterations)
        self.loop_iterations += sol.iterations
        v = sol.v
        self.v_rail, self.rail_slope = v, sol.slope
        u.Fy, u.Mz, u.Tspin = res.Fy_ws, res.Mz_ws, res.Tspin_ws
        xdot = np.empty(N_X)
        xdot[:N_STATES] = derivatives(t, x, u, self.p)
        xdot[N_STATES:] = v
        return xdot, res

    def modes_at(self, t: float, X: np.ndarray, modes_prev: np.ndarray) -> np.ndarray:
        """The consistency procedure's modes at ``(t, X)`` from ``modes_prev``."""
        return self.evaluate(t, X, modes_prev)[1].modes

    def rk4(self, t: float, X: np.ndarray, h: float, modes: np.ndarray) -> np.ndarray:
        k1, _ = self.evaluate(t, X, modes)
        k2, _ = self.evaluate(t + 0.5 * h, X + 0.5 * h * k1, modes)
        k3, _ = self.evaluate(t + 0.5 * h, X + 0.5 * h * k2, modes)
        k4, _ = self.evaluate(t + h, X + h * k3, modes)
        return X + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _record(t: float, X: np.ndarray, res: Any, modes: np.ndarray,
            out: dict[str, list[float]]) -> None:
    """Append one sample, with the co-simulation recorder's column names."""
    out.setdefault("t_s", []).append(t)
    x = X[:N_STATES]
    rows = {**{f"vehicle.{name}": x[STATE[name]]
               for name in ("y_ws", "psi_ws", "vy_ws", "dpsi_ws", "omega_ws", "y_T", "psi_T")},
            "wheelrail.y_rail_L": X[RAIL_L], "wheelrail.y_rail_R": X[RAIL_R],
            "wheelrail.Y_L": res.Y_L, "wheelrail.Y_R": res.Y_R,
            "wheelrail.F_rail_L": res.F_rail_L, "wheelrail.F_rail_R": res.F_rail_R,
            "wheelrail.W_L": res.work["L1"] + res.work["L2"],
            "wheelrail.W_R": res.work["R1"] + res.work["R2"], "wheelrail.mode": modes,
            # per patch: T-gamma and Hertz area, the wear indices' inputs (model.md §2.6)
            **{f"wheelrail.W_{p}": w for p, w in res.work.items()},
            **{f"wheelrail.A_{p}": a for p, a in (res.area or {}).items()}}
    for name, arr in rows.items():
        for i, value in enumerate(np.atleast_1d(arr), start=1):
            out.setdefault(f"{name}[{i}]", []).append(float(value))
    for name, k in (("y_c", Q_YC), ("psi_c", Q_PC), ("phi_c", Q_FC)):
        out.setdefault(f"vehicle.{name}", []).append(float(x[k]))


def run_reference(inputs: ModelInputs, t_end: float,
                  params: ReferenceParams = ReferenceParams(),
                  progress: Callable[[float], None] | None = None,
                  stop: Callable[[], bool] | None = None) -> ReferenceResult:
    """Integrate the 42-state system from the centred start to ``t_end`` [s].

    ``progress(t)`` is called after every step; ``stop()`` is asked after every step and
    a True ends the run there, that point recorded (``t_s[-1]`` is the time reached):
    the orchestrator passes its Ctrl-C flag.
    """
    if not (math.isfinite(t_end) and t_end > 0):
        raise ReferenceInputError(f"reference solver: t_end = {t_end!r} s; allowed: > 0")
    wall = time.perf_counter()
    model = ReferenceModel(inputs)
    model.loop_atol = params.loop_atol
    model.loop_max_iterations = params.loop_max_iterations
    X = model.initial_state()
    modes = np.zeros(N_WS, dtype=np.int64)
    _, res = model.evaluate(0.0, X, modes)
    modes = res.modes.copy()
    n_steps = int(math.ceil(t_end / params.h - 1e-9))
    out: dict[str, list[float]] = {}
    _record(0.0, X, res, modes, out)
    changes: list[tuple[float, int, int, int]] = []
    t = 0.0
    steps = 0
    for n in range(n_steps):
        t0 = n * params.h
        t1 = min((n + 1) * params.h, t_end)
        t = t0
        while t < t1 - 1e-15:
            X_new = model.rk4(t, X, t1 - t, modes)
            new_modes = model.modes_at(t1, X_new, modes)
            if np.array_equal(new_modes, modes):
                X, t = X_new, t1
                break
            # a switch inside [t, t1]: bisect until bracketed within the tolerance
            lo, hi, X_lo = t, t1, X
            while hi - lo > params.tolerance:
                mid = 0.5 * (lo + hi)
                X_mid = model.rk4(lo, X_lo, mid - lo, modes)
                if np.array_equal(model.modes_at(mid, X_mid, modes), modes):
                    lo, X_lo = mid, X_mid
                else:
                    hi = mid
            X_hi = model.rk4(lo, X_lo, hi - lo, modes)
            switched = model.modes_at(hi, X_hi, modes)
            for k in np.nonzero(switched != modes)[0]:
                changes.append((hi, int(k) + 1, int(modes[k]), int(switched[k])))
            X, t, modes = X_hi, hi, switched.copy()
        steps += 1
        check_state(t, X[:N_STATES])
        stopped = stop is not None and stop()
        if (n + 1) % params.record_every == 0 or n == n_steps - 1 or stopped:
            _, res = model.evaluate(t, X, modes)
            _record(t, X, res, modes, out)
        if progress is not None:
            progress(t)
        if stopped:
            break
    cols = {k: np.asarray(v) for k, v in out.items()}
    return ReferenceResult(columns=cols, mode_changes=changes, steps=steps,
                           rhs_evaluations=model.evaluations,
                           loop_iterations=model.loop_iterations,
                           wall_time_s=time.perf_counter() - wall)
