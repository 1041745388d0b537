"""Closed-form checks of the stability analysis (docs/model.md §5.5).

- Wickens' restrained wheelset: one wheelset on lateral and yaw springs to a fixed
  frame, Kalker linear creep with constant coefficients, a cone of conicity ``λ``
  (no gravitational stiffness, no spin creep): critical speed and frequency from
  the Routh–Hurwitz boundary of its quartic (:func:`wickens_restrained`).
- Klingel's kinematic frequency ``ω = V √(λ/(r0 a))`` of a free wheelset at low
  speed (:func:`klingel_frequency`), on the stand-in and on the model's own contact.
- The growth rate of a small hunting eigenvector integrated through the nonlinear
  reference model, against the eigenvalue's real part (:func:`growth_rate_check`).

The linearisations are those of :mod:`.stability` (central differences of the
model's right-hand sides); only the reference values here are closed forms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy import linalg

from railcosim.fmus.vehicle.eom import VehicleInputs, derivatives, initial_state
from railcosim.fmus.vehicle.layout import N_STATES, N_WS, wheelset_states
from railcosim.fmus.vehicle.parameter_set import VehicleParams
from railcosim.fmus.wheelrail.geometry_table import RUN_FIELDS

from .reference_solver import RAIL_L, RAIL_R
from .stability import (
    DEFAULT_EPS,
    STATE_SCALE,
    LinearModel,
    Mode,
    StabilityModel,
    jacobian,
    kinetic_shares,
    mass_weights,
)
from .vehicle_standalone import LinearContact

#: Wheelset 1's states in the 34/42-state vector: y, psi, their rates, the spin.
WHEELSET_1 = np.array(wheelset_states(0))


@dataclass(frozen=True)
class Wickens:
    """Closed-form boundary of a restrained wheelset: ``V_c`` [m/s], ``ω`` [rad/s]."""

    critical_speed: float
    omega: float

    @property
    def frequency_Hz(self) -> float:
        return self.omega / (2.0 * math.pi)


def wickens_restrained(m: float, I: float, k_y: float, k_psi: float, f11: float,
                       f22: float, a: float, r0: float, lam: float) -> Wickens:
    """Hopf boundary of ``m ÿ + 2f22(ẏ/V − ψ) + k_y y = 0``,
    ``I ψ̈ + 2f11 a(aψ̇/V + λy/r0) + k_ψ ψ = 0`` (docs/model.md §5.5, Wickens 1965).

    With ``α = 2 f22``, ``β = 2 f11 a²``, ``C = 4 f11 f22 a λ/r0`` the characteristic
    quartic is ``(m s² + α s/V + k_y)(I s² + β s/V + k_ψ) + C``; on ``s = iω`` its
    imaginary part gives ``ω² = (α k_ψ + β k_y)/(m β + I α)`` (independent of V) and
    its real part ``V² = α β ω² / ((m ω² − k_y)(I ω² − k_ψ) + C)``.
    """
    alpha, beta = 2.0 * f22, 2.0 * f11 * a * a
    C = 4.0 * f11 * f22 * a * lam / r0
    w2 = (alpha * k_psi + beta * k_y) / (m * beta + I * alpha)
    den = (m * w2 - k_y) * (I * w2 - k_psi) + C
    if den <= 0:
        raise ValueError("no Hopf boundary: the restrained wheelset is stable at every speed")
    return Wickens(math.sqrt(alpha * beta * w2 / den), math.sqrt(w2))


def klingel_frequency(V: float, lam: float, r0: float, a: float) -> float:
    """Klingel's kinematic hunting frequency ``V √(λ/(r0 a))/(2π)`` [Hz]."""
    return V * math.sqrt(lam / (r0 * a)) / (2.0 * math.pi)


def _oscillatory(A: np.ndarray, weights: np.ndarray) -> list[Mode]:
    lam, vec = linalg.eig(A)
    modes = [Mode(complex(lam[i]), kinetic_shares(vec[:, i], weights))
             for i in range(len(lam)) if lam[i].imag > 1e-9]
    return sorted(modes, key=lambda m: -m.eigenvalue.real)


def _embed(sub: np.ndarray, n: int) -> np.ndarray:
    """A mode vector of wheelset 1's states put into the full state (for the shares)."""
    v = np.zeros(n, dtype=complex)
    v[WHEELSET_1] = sub
    return v


class RestrainedWheelset:
    """Wheelset 1 of the vehicle model on its primary springs to a fixed truck frame,
    with the linear stand-in contact (``vehicle_standalone.LinearContact``).

    The trucks and car body are held centred (not perturbed), so the primary lateral
    and yaw springs restrain the wheelset with ``k_y = 2 k_py``, ``k_ψ = 2 k_px d_p²``
    (V-5, V-6). The Jacobian is that of ``eom.derivatives`` over wheelset 1's
    states.
    """

    def __init__(self, p: VehicleParams, contact: LinearContact, eps: float = DEFAULT_EPS):
        self.p = p.with_values(c_px=0.0, c_py=0.0, k_b2=0.0, k_s2=0.0, G=0.0)
        self.contact = contact
        self.eps = eps

    def rhs(self, x: np.ndarray, V: float) -> np.ndarray:
        Fy, Mz, Ts, _ = self.contact.forces(x, np.zeros(N_WS), self.p, V)
        return derivatives(0.0, x, VehicleInputs(V=V, Fy=Fy, Mz=Mz, Tspin=Ts), self.p)

    def linearise(self, V: float) -> LinearModel:
        x0 = initial_state(self.p, V)

        def sub(z: np.ndarray) -> np.ndarray:
            x = x0.copy()
            x[WHEELSET_1] = z
            return self.rhs(x, V)[WHEELSET_1]

        A = jacobian(sub, x0[WHEELSET_1], self.eps * STATE_SCALE[WHEELSET_1])
        w = mass_weights(self.p)
        lam, vec = linalg.eig(A)
        modes = sorted((Mode(complex(lam[i]), kinetic_shares(_embed(vec[:, i], N_STATES), w))
                        for i in range(len(lam)) if lam[i].imag > 1e-9),
                       key=lambda m: -m.eigenvalue.real)
        return LinearModel(V=V, A=A, x_eq=x0, residual=0.0, modes=modes)

    def closed_form(self) -> Wickens:
        p, c = self.p, self.contact
        return wickens_restrained(p.m_w, p.I_wz, 2.0 * p.k_py, 2.0 * p.k_px * p.d_p ** 2,
                                  c.f11, c.f22, p.a, p.r_o, c.conicity)


def contact_centre(sm: StabilityModel, h: float = 1.0e-6) -> dict[str, float]:
    """Rolling radius, arm and local conicity of the model's contact table at the centre
    (``λ = d(r_L − r_R)/dy / 2`` by central differences of the table)."""
    table = sm.model.contact.table
    e = np.array([[-h, 0.0, h], [-h, 0.0, h]])  # both wheels at their excursion y (C-9)
    q = table.evaluate_both(e)
    r, arm = q[RUN_FIELDS.index("r")], q[RUN_FIELDS.index("arm")]
    dr = r[0] - r[1]  # r_L - r_R at y = -h, 0, +h
    return {"r0": float(r[0, 1]), "a": float(0.5 * (arm[0, 1] + arm[1, 1])),
            "conicity": float((dr[2] - dr[0]) / (2.0 * h) / 2.0)}


def free_wheelset_model(sm: StabilityModel, V: float) -> LinearModel:
    """Wheelset 1 of the full model (its rails included) with its primary springs
    removed and every other body held: the Jacobian of the reference right-hand side
    over ``y, ψ, ẏ, ψ̇, Ω`` of wheelset 1 and its two rails."""
    sm.model.p = sm.params.with_values(k_px=0.0, k_py=0.0, c_px=0.0, c_py=0.0, k_b2=0.0,
                                       k_s2=0.0, G=0.0)
    x_eq, _ = sm.equilibrium(V)
    idx = np.r_[WHEELSET_1, RAIL_L.start, RAIL_R.start]

    def sub(z: np.ndarray) -> np.ndarray:
        X = x_eq.copy()
        X[idx] = z
        return sm.rhs(X)[idx]

    A = jacobian(sub, x_eq[idx], sm.eps * STATE_SCALE[idx])
    lam = linalg.eigvals(A)
    modes = [Mode(complex(v), {}) for v in sorted(lam, key=lambda v: -v.real) if v.imag > 1e-9]
    return LinearModel(V=V, A=A, x_eq=x_eq, residual=0.0, modes=modes)


def growth_rate_check(sm: StabilityModel, V: float, amplitude: float = 1.0e-4,
                      t_end: float = 0.5, h: float = 2.5e-4) -> tuple[float, float]:
    """Integrate the least-damped eigenvector (wheelset 1 lateral amplitude
    ``amplitude`` [m]) through the nonlinear model (the contact's own friction, the
    reference solver's RK4); return (eigenvalue real part, measured growth rate).

    The measured rate is ``ln|z(t_end)/z(0)|/t_end`` of the mode's coordinate
    ``z = wᴴ(X − X_eq)`` (``w`` its left eigenvector), which the other modes leave out.
    """
    lm = sm.linearise(V)
    lam, wl, vr = linalg.eig(lm.A, left=True, right=True)
    k = int(np.argmax(lam.real))
    v = vr[:, k] / vr[0, k] * amplitude
    w = wl[:, k]
    model = sm.model
    model.contact.params = replace(model.contact.params, mu=sm.mu)
    X = lm.x_eq + np.real(v)
    modes = np.zeros(N_WS, dtype=np.int64)
    z0 = np.vdot(w, X - lm.x_eq)
    n = int(round(t_end / h))
    for i in range(n):
        X = model.rk4(i * h, X, h, modes)
    z1 = np.vdot(w, X - lm.x_eq)
    # the real initial state excites the mode and its conjugate equally: |z| is that
    # of the mode alone because w of the conjugate is orthogonal to v
    return float(lam[k].real), float(math.log(abs(z1) / abs(z0)) / (n * h))
