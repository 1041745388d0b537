"""The in-process reference solver against independent expectations and the co-simulation.

Fast tests: symmetry on tangent track (nothing moves, both engines), the CLI engine
switch. Slow tests (``make test-all``): convergence of the co-simulation to the
reference on the demo's curve entry and the located first flange contact.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from railcosim.analysis.reference_solver import ReferenceParams, run_reference
from railcosim.orchestrator.cli import app
from railcosim.orchestrator.cosim.step_policies import make_policy
from railcosim.orchestrator.engines.reference_system import model_inputs
from railcosim.orchestrator.report.results import validate_summary
from railcosim.orchestrator.study.runner import build_system, run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "scenarios" / "paper" / "conventional_new_aar.toml"
LATERAL = [f"vehicle.{r}[{i}]" for r in ("y_ws", "psi_ws") for i in range(1, 5)]


@pytest.fixture(scope="module")
def built(fmu_path, tmp_path_factory):
    """The three FMUs in one folder (the runner takes a folder)."""
    paths = {k: fmu_path(k) for k in ("Track", "WheelRail", "Vehicle")}
    if len({p.parent for p in paths.values()}) == 1:
        return paths
    from railcosim.fmus.buildtools.fmu_build import build_all

    out = tmp_path_factory.mktemp("fmus_together")
    return {p.stem: p for p in build_all(out, list(paths))}


def _tangent(t_end: str = "0.1 s"):
    return load_scenario(DEMO, {"track.layout": "tangent", "run.t_end": t_end,
                                "output.decimation": "1"})


def test_reference_on_tangent_track_nothing_moves(built):
    sc = _tangent()
    ref = run_reference(model_inputs(build_system(sc, built["Track"].parent)), sc.t_end_s,
                        ReferenceParams(record_every=1))
    for name in LATERAL:
        assert np.max(np.abs(ref.columns[name])) < 1e-12, name
    assert ref.mode_changes == []
    # spin: the drive torque is balanced by longitudinal creep, no drift beyond it
    omega = ref.columns["vehicle.omega_ws[1]"]
    assert np.all(np.isfinite(omega))


#: On tangent track the centred vehicle is a symmetric equilibrium: the left and right
#: rails spread equally, and the rail-velocity solve inside WheelRail (T-17) keeps the
#: symmetry to rounding. Curving moves the wheelsets by millimetres.
AT_REST_M = 1.0e-12


class _LateralPeak:
    """Observer: largest |y_ws|, |psi_ws| over the accepted steps."""

    def __init__(self) -> None:
        self.peak = 0.0

    def on_step(self, master, t_ns, h_ns) -> None:
        for row in ("y_ws", "psi_ws"):
            self.peak = max(self.peak, float(np.max(np.abs(master.value("vehicle", row)))))


def test_cosim_on_tangent_track_nothing_moves(built):
    sc = _tangent("0.3 s")
    peak = _LateralPeak()
    res = run_scenario(sc, fmu_dir=built["Track"].parent, observers=[peak])
    assert res.complete
    for name in LATERAL:
        assert np.max(np.abs(res.columns[name])) < AT_REST_M, name
    assert peak.peak < AT_REST_M  # at every accepted step, not only the recorded ones
    # the rails do spread (so the symmetry is not trivial), equally on both sides
    y_l = res.columns["wheelrail.y_rail_L[1]"]
    assert np.max(np.abs(y_l)) > 1e-6
    np.testing.assert_allclose(y_l, -res.columns["wheelrail.y_rail_R[1]"], rtol=1e-9,
                               atol=1e-15)


def test_cli_runs_the_reference_engine(built, tmp_path):
    out = tmp_path / "ref"
    res = CliRunner().invoke(app, ["run", str(DEMO), "--out", str(out), "--engine",
                                   "reference", "--set", 'run.t_end="0.05 s"'])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert validate_summary(summary) == []
    assert summary["complete"] is True
    assert summary["t_end_s"] == pytest.approx(0.05)
    # the reference records the per-patch T-gamma and area too: the wear block is there
    lead = summary["wear"]["leading_outer_wheel"]
    assert lead["tread"]["t_gamma_steady_N"] == pytest.approx(
        summary["leading_outer_wheel"]["work_steady_J_per_m"]
        - lead["flange"]["t_gamma_steady_N"], rel=1e-9, abs=1e-9)


@pytest.mark.slow
def test_cosim_converges_to_the_reference_through_the_first_flange_contact(built):
    """Peak leading-outer-wheel force and work over the first 2 s (first flange
    contacts at about 1.07 and 1.69 s): co-simulation error against the reference
    falls about linearly with the step and is below 0.1 % at 0.5 ms; the located
    switch instant approaches the reference's. (A window ending just after the
    first contact would compare the transient work spike at the switch, which the
    reference samples only every step.)"""
    sc = load_scenario(DEMO, {"run.t_end": "2.0 s", "output.decimation": "1"})
    fmu_dir = built["Track"].parent
    ref = run_reference(model_inputs(build_system(sc, fmu_dir)), sc.t_end_s,
                        ReferenceParams(h=2.5e-4, record_every=1))
    t_ref = ref.mode_changes[0][0]
    y_ref = np.max(np.abs(ref.columns["wheelrail.Y_R[1]"]))
    w_ref = np.max(np.abs(ref.columns["wheelrail.W_R[1]"]))
    errs, dts = [], []
    for step in (5e-4, 2.5e-4):
        policy = make_policy("fixed", {"step_s": step})
        res = run_scenario(sc, policy=policy, fmu_dir=fmu_dir)
        y = np.max(np.abs(res.columns["wheelrail.Y_R[1]"]))
        w = np.max(np.abs(res.columns["wheelrail.W_R[1]"]))
        errs.append(max(abs(y / y_ref - 1), abs(w / w_ref - 1)))
        dts.append(abs(res.stats.mode_changes[0].t_s - t_ref))
    assert errs[0] < 1e-3 and errs[1] < errs[0]
    assert dts[1] < dts[0] < 2e-3
