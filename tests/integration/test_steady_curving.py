"""Steady curving: the co-simulation's steady state against an independent quasi-static
equilibrium of the same model, and the forced-steered truck's radial alignment.

Both run the full curve entry (slow; ``make test-all``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railcosim.analysis.reference_solver import N_X, ReferenceModel
from railcosim.fmus.vehicle.eom import N_POS, N_STATES, SL_OMEGA
from railcosim.orchestrator.engines.reference_system import model_inputs
from railcosim.orchestrator.report.results import steady_mean
from railcosim.orchestrator.study.runner import build_system, run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
POS = ([f"vehicle.{r}[{i}]" for r in ("y_ws", "psi_ws") for i in range(1, 5)]
       + [f"vehicle.{r}[{i}]" for r in ("y_T", "psi_T") for i in (1, 2)]
       + ["vehicle.y_c", "vehicle.psi_c", "vehicle.phi_c"])
#: Newton's finite-difference steps per unknown: positions [m], yaws [rad], spins
#: [rad/s], rails [m]
FD_STEPS = np.concatenate([np.full(12, 1e-7), [1e-7, 1e-8, 1e-8], np.full(4, 1e-5),
                           np.full(8, 1e-9)])


def quasi_static(model: ReferenceModel, t: float, modes: np.ndarray,
                 z0: np.ndarray) -> np.ndarray:
    """Positions, spins and rail displacements with every rate and acceleration zero.

    Unknowns: 15 body positions, 4 spin speeds, 8 rail displacements; residuals: the
    15 accelerations, 4 spin accelerations and 8 rail velocities of the reference
    model at time ``t`` (all stations in the body of the curve), modes held; Newton
    with a central-difference Jacobian (the model is smooth within a mode).
    """
    def unpack(z: np.ndarray) -> np.ndarray:
        X = np.zeros(N_X)
        X[:N_POS], X[SL_OMEGA], X[N_STATES:] = z[:15], z[15:19], z[19:27]
        return X

    def resid(z: np.ndarray) -> np.ndarray:
        xd, _ = model.evaluate(t, unpack(z), modes)
        return np.concatenate([xd[15:30], xd[30:34], 1e3 * xd[N_STATES:]])

    z = z0.copy()
    for _ in range(20):
        r = resid(z)
        if np.max(np.abs(r)) < 1e-8:
            return unpack(z)
        J = np.empty((27, 27))
        for k in range(27):
            dz = np.zeros(27)
            dz[k] = FD_STEPS[k]
            J[:, k] = (resid(z + dz) - resid(z - dz)) / (2 * FD_STEPS[k])
        z = z - np.linalg.solve(J, r)
    raise AssertionError(f"quasi-static Newton did not converge: residual {np.max(np.abs(r))}")


@pytest.mark.slow
def test_steady_state_matches_an_independent_quasi_static_equilibrium():
    sc = load_scenario(PAPER / "conventional_new_aar.toml", {"output.decimation": "1"})
    res = run_scenario(sc)
    assert res.complete, res.error
    cols = {k: np.asarray(v) for k, v in res.columns.items()}
    t = cols["t_s"]
    model = ReferenceModel(model_inputs(build_system(sc)))
    # Newton's test is 1e-8 on 1e3 * v_rail: the rail velocities must be solved well
    # below it (the solve stops at its tolerance, T-17)
    model.loop_atol = 1e-12
    modes = np.array([int(cols[f"wheelrail.mode[{i}]"][-1]) for i in range(1, 5)])
    # start Newton away from the co-simulation's answer: 20 um, 50 urad off
    z0 = np.concatenate([[cols[c][-1] for c in POS],
                         [cols[f"vehicle.omega_ws[{i}]"][-1] for i in range(1, 5)],
                         [cols[f"wheelrail.y_rail_{s}[{i}]"][-1]
                          for s in "LR" for i in range(1, 5)]])
    z0[0:4] += 2e-5
    z0[4:8] += 5e-5
    X = quasi_static(model, float(t[-1]), modes, z0)
    _, contact = model.evaluate(float(t[-1]), X, modes)
    work = contact.work["R1"] + contact.work["R2"]
    # The state reached at t_end is compared (not the mean over the last 0.5 s): the
    # trucks' yaw still creeps in the friction damper's viscous band (time constant
    # c_o/K of seconds), which moves the trailing wheelsets' forces by ~1 % over 0.5 s.
    for i in range(4):
        assert contact.Y_R[i] == pytest.approx(cols[f"wheelrail.Y_R[{i + 1}]"][-1], rel=0.01)
        assert work[i] == pytest.approx(cols[f"wheelrail.W_R[{i + 1}]"][-1], rel=0.01)
        assert X[4 + i] == pytest.approx(cols[f"vehicle.psi_ws[{i + 1}]"][-1], rel=0.01)
        assert X[i] == pytest.approx(cols[f"vehicle.y_ws[{i + 1}]"][-1], rel=0.01)
    # and the paper's figure of merit, the leading outer wheel's steady force
    assert contact.Y_R[0] == pytest.approx(steady_mean(t, cols["wheelrail.Y_R[1]"]), rel=0.01)


@pytest.mark.slow
def test_forced_steered_trailing_wheelsets_come_out_nearly_radial():
    """Single-point (Heumann) profile, where no flange creep disturbs the linkage: the
    trailing wheelset of each truck runs within a tenth of the kinematic b/R of radial."""
    sc = load_scenario(PAPER / "forced_steered_heumann.toml")
    res = run_scenario(sc)
    assert res.complete, res.error
    b_over_r = 3.75 * 0.3048 / sc.track.radius_m
    for ws in res.summary["wheelsets"][1::2]:
        assert abs(ws["steady_aoa_rad"]) < 0.1 * b_over_r
