"""Linear mode frequencies of the vehicle model for each truck design (model.md §3.10).

Linearises ``eom.derivatives`` about the centred vehicle on tangent track
(central differences; the model is linear there) with the wheelsets held (no
contact) and all dampers off, and prints the undamped natural frequencies with the
dominant degrees of freedom of each mode (kinetic-energy shares).

Run: ``.venv/bin/python benchmarks/vehicle_modes.py``
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

from railcosim.fmus.vehicle.eom import STATE_NAMES, VehicleInputs, derivatives
from railcosim.fmus.vehicle.eom import initial_state as _x0
from railcosim.fmus.vehicle.parameter_set import PROFILES, TRUCK_DESIGNS, load_design

FREE = list(range(8, 15))  # y_T1, y_T2, psi_T1, psi_T2, y_c, psi_c, phi_c
V = 13.716


def modes(p):
    p = p.with_values(c_px=0.0, c_py=0.0, c_sy=0.0, c_sz=0.0, c_o=0.0, T_o=0.0)
    u = VehicleInputs(V=V)
    x0 = _x0(p, V)
    J = np.zeros((7, 7))
    for c, k in enumerate(FREE):
        e = np.zeros(34)
        e[k] = 1e-4
        J[:, c] = (derivatives(0, x0 + e, u, p) - derivatives(0, x0 - e, u, p))[
            [f + 15 for f in FREE]] / 2e-4
    m = np.array([p.m_T, p.m_T, p.I_Tz, p.I_Tz, p.m_c, p.I_cz, p.I_cx])
    K = -np.diag(m) @ J
    K = 0.5 * (K + K.T)
    w2, vec = linalg.eigh(K, np.diag(m))
    out = []
    for i in np.argsort(w2):
        share = m * vec[:, i] ** 2
        share /= share.sum()
        order = np.argsort(share)[::-1]
        label = " + ".join(f"{STATE_NAMES[FREE[j]]} {share[j]:.0%}" for j in order[:2]
                           if share[j] > 0.05)
        out.append((np.sqrt(w2[i]) / (2 * np.pi), label))
    return out


def main() -> None:
    for design in TRUCK_DESIGNS:
        for profile in PROFILES:
            print(f"{design} / {profile} (wheelsets held, undamped):")
            for f, label in modes(load_design(design, profile)):
                print(f"  {f:8.3f} Hz  {label}")


if __name__ == "__main__":
    main()
