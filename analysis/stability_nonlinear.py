"""Nonlinear critical speed: constant-speed runs on tangent track from a large lateral
disturbance through the reference model (docs/model.md §5.8).

At each speed the vehicle starts centred except for every wheelset displaced
laterally by ``y0``, and is integrated with the reference solver's RK4 at the
scenario's friction (saturated creep, flange contact, the Coulomb yaw damper with
its band) and axle torque, the contact modes re-evaluated after every step. The
response is a limit cycle when the peak wheelset lateral displacement over the
last ``window`` seconds is above ``threshold`` and no smaller than ``sustain``
times the peak one second earlier (not decaying); the nonlinear critical
speed is the lowest speed with a limit cycle (``benchmarks/stability_nonlinear.py``
runs a grid of speeds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railcosim.fmus.vehicle.eom import VehicleDivergenceError, check_state, initial_state
from railcosim.fmus.vehicle.layout import N_STATES, N_WS, Q_YW
from railcosim.fmus.wheelrail.contact_procedure import ContactInputError

from .inputs import ModelInputs
from .reference_solver import N_X
from .stability import TangentModel


@dataclass(frozen=True)
class Response:
    """Peak wheelset lateral displacement [m] in each window of the run; ``diverged``:
    the run ended early (a wheel unloaded or a state out of bounds) with its reason."""

    speed: float
    window_peaks: tuple[float, ...]
    limit_cycle: bool
    diverged: str | None = None


def response(inputs: ModelInputs, V: float, y0: float = 5.0e-3, t_end: float = 4.0,
             window: float = 0.5, threshold: float = 0.5e-3, sustain: float = 0.98,
             h: float = 2.5e-4) -> Response:
    """One constant-speed run on tangent track from the disturbance ``y0`` [m]."""
    model = TangentModel(inputs)
    model.V = V
    X = np.zeros(N_X)
    X[:N_STATES] = initial_state(model.p, V)
    X[Q_YW] = y0
    modes = model.modes_at(0.0, X, np.zeros(N_WS, dtype=np.int64)).copy()
    n = int(round(t_end / h))
    first = int(round(window / h))
    peaks = np.zeros(n)
    for i in range(n):
        try:
            X = model.rk4(i * h, X, h, modes)
            check_state((i + 1) * h, X[:N_STATES])
            modes = model.modes_at((i + 1) * h, X, modes).copy()
        except (ContactInputError, VehicleDivergenceError) as exc:
            wp = tuple(float(peaks[k:min(k + first, i)].max())
                       for k in range(0, max(i, 1), first) if k < i) or (y0,)
            return Response(V, wp, True, f"t = {(i + 1) * h:.3f} s: {exc}")
        peaks[i] = np.max(np.abs(X[Q_YW]))
    wp = tuple(float(peaks[k:k + first].max()) for k in range(0, n - first + 1, first))
    back = min(len(wp) - 1, max(1, int(round(1.0 / window))))
    return Response(V, wp, wp[-1] > threshold and wp[-1] >= sustain * wp[-1 - back])

