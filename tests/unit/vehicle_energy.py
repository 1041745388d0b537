"""The vehicle's energy, for the conservation check of model.md V-21 (test helper).

Not model code: the FMU never evaluates an energy. The tests of
``test_vehicle_eom.py`` (energy conserved without dampers, to fourth order) and
``test_vehicle_suspension.py`` (the strain energy is the integral of the hardening
law) import it; pytest's default import mode puts this folder on ``sys.path``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from railcosim.fmus.vehicle.eom import VehicleInputs, frame_terms, structure
from railcosim.fmus.vehicle.layout import N_POS, N_ROWS, Q_FC, ROW_PY, ROW_PZ, ROW_SY, X_OMEGA
from railcosim.fmus.vehicle.parameter_set import VehicleParams


def hardening_energy(
    delta: np.ndarray | float,
    breakpoints: Sequence[float] = (),
    slope_ratios: Sequence[float] = (),
) -> np.ndarray:
    """Strain energy per unit base stiffness of ``suspension.hardening_shape`` [m^2] (V-4).

    ``E(delta) = delta^2/2 + sum_n (r_n - r_{n-1}) * max(|delta| - d_n, 0)^2 / 2``,
    so that ``dE/d delta = H(delta)``.
    """
    d = np.asarray(delta, dtype=float)
    out = 0.5 * d * d
    prev = 1.0
    for dn, rn in zip(breakpoints, slope_ratios, strict=True):
        out = out + 0.5 * (rn - prev) * np.maximum(np.abs(d) - dn, 0.0) ** 2
        prev = rn
    return out


def potential_energy(x: np.ndarray, inputs: VehicleInputs, params: VehicleParams) -> float:
    """Elastic plus gravitational potential energy [J] (tangent track; for V-21 checks).

    Springs (with hardening), interaxle springs, and the pendulum term
    ``-m_c a_z h_cs phi_c^2 / 2`` whose gradient is the destabilising roll moment of V-17.
    """
    p = params
    fr = frame_terms(inputs, p)
    st = structure(p)
    d = st.D @ x[0:N_POS] + fr.d0
    e = 2.0 * p.k_py * np.sum(hardening_energy(d[ROW_PY], p.py_breakpoints,
                                               p.py_slope_ratios))
    e += 2.0 * p.k_px * np.sum(hardening_energy(p.d_p * d[ROW_PZ], p.px_breakpoints,
                                                p.px_slope_ratios))
    lin = slice(ROW_SY.start, N_ROWS)
    e += 0.5 * np.sum(st.k_el[lin] * d[lin] ** 2)
    e -= 0.5 * fr.pend * x[Q_FC] ** 2
    return float(e)


def kinetic_energy(x: np.ndarray, params: VehicleParams) -> float:
    """Kinetic energy of the body motions in the track-following frames [J] (V-21)."""
    v = x[N_POS:2 * N_POS]
    return float(0.5 * (np.sum(structure(params).mass * v**2)
                        + params.I_wy * np.sum(x[X_OMEGA] ** 2)))
