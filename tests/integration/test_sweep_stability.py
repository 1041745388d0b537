"""``railcosim sweep --study stability`` with the real model on a local Dask cluster.

Checks that can fail:

- a row at a speed holds the eigenvalue that ``stability.StabilityModel`` gives
  directly at that speed (through Dask, JSON and the parquet table);
- the sign of that real part flips across the critical speed that
  ``railcosim stability`` reports;
- a vehicle parameter given as ``vehicle.k_px`` (the Vehicle FMU's ``overrides``
  string, its units converted by the FMU) gives the eigenvalue of
  ``StabilityModel(overrides={"k_px": SI})`` (``VehicleParams.with_values``);
- without a varied speed a point's critical speed is the one ``railcosim
  stability --vehicle-param`` finds on the same grid;
- resume, failure as a row, the summary schema (ours and ``jsonschema``), bad input.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pandas as pd
import pytest
from typer.testing import CliRunner

from railcosim.analysis.stability import DAMPER_READINGS, StabilityModel
from railcosim.orchestrator.cli import app
from railcosim.orchestrator.engines.reference_system import model_inputs
from railcosim.orchestrator.report.results import KIND_SCHEMAS, load_schema, validate_summary
from railcosim.orchestrator.study.runner import build_system
from railcosim.orchestrator.study.scenario import load_scenario
from railcosim.orchestrator.study.sweep_stability import (
    POINTS,
    TABLE,
    build_stability_grid,
    execute_stability,
    make_study,
)

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "scenarios" / "paper" / "conventional_new_aar.toml"
LBF, INCH, MPH = 4.4482216152605, 0.0254, 0.44704


@pytest.fixture(scope="module")
def critical_removed(fmu_dir, tmp_path_factory):
    """The demo vehicle's critical speed, damper removed, as ``railcosim stability`` says."""
    out = tmp_path_factory.mktemp("stab")
    res = CliRunner().invoke(app, ["stability", str(DEMO), "--speeds", "80..100 mph",
                                   "--n-speeds", "3", "--reading", "damper_removed",
                                   "--no-plots", "--out", str(out), "--fmu-dir", str(fmu_dir)])
    assert res.exit_code == 0, res.output
    data = json.loads((out / "stability.json").read_text())["damper_removed"]
    assert data["critical_speed_m_s"] is not None
    return data["critical_speed_m_s"], data["frequency_Hz"]


def _sweep(vary, out, fmu_dir, cluster, sets=None, **study):
    st = make_study(fmu_dir=fmu_dir, **study)
    tasks = build_stability_grid(DEMO, vary, out, sets, st)
    return tasks, execute_stability(tasks, out, st, scheduler=cluster.scheduler_address)


@pytest.fixture(scope="module")
def system(fmu_dir):
    return model_inputs(build_system(load_scenario(DEMO), fmu_dir))


def _direct(system, reading, V, overrides=None):
    """A fresh model at one speed, as a sweep point makes it."""
    return StabilityModel(system, reading, overrides).linearise(V).least_damped


def test_rows_at_speeds_are_the_direct_eigenvalues_and_flip_across_the_critical_speed(
        fmu_dir, system, cluster, critical_removed, tmp_path):
    vc, fc = critical_removed
    speeds = (vc - 0.3, vc + 0.3)
    out = tmp_path / "sw"
    tasks, records = _sweep([f"speed={speeds[0]:.4f}m/s,{speeds[1]:.4f}m/s"], out, fmu_dir,
                            cluster)
    assert [r["status"] for r in records] == ["ok", "ok"], records
    df = pd.read_parquet(out / f"{TABLE}.parquet")
    assert list(df["vehicle.speed"]) == [f"{v:.4f}m/s" for v in speeds]
    for row, V in zip(df.to_dict("records"), speeds, strict=True):
        assert row["summary.speed_m_s"] == pytest.approx(round(V, 4), rel=1e-12)
        for reading in DAMPER_READINGS:
            m = _direct(system, reading, round(V, 4))
            col = f"summary.{reading}."
            assert row[col + "least_damped_re_1_per_s"] == pytest.approx(
                m.eigenvalue.real, rel=1e-7, abs=1e-9)
            assert row[col + "least_damped_frequency_Hz"] == pytest.approx(m.frequency_Hz,
                                                                          rel=1e-9)
            assert row[col + "least_damped_damping_ratio"] == pytest.approx(
                m.damping_ratio, rel=1e-7, abs=1e-10)
            assert row[col + "stable"] == (m.eigenvalue.real <= 0)
    re = df["summary.damper_removed.least_damped_re_1_per_s"].tolist()
    assert re[0] < 0 < re[1]  # the hunting mode crosses at the reported critical speed
    assert df["summary.damper_removed.stable"].tolist() == [True, False]
    f = df["summary.damper_removed.least_damped_frequency_Hz"]
    assert f.tolist() == pytest.approx([fc, fc], rel=0.02)
    # in band the vehicle is stable here (its critical speed is higher, model.md §5.7)
    assert df["summary.damper_in_band.stable"].tolist() == [True, True]
    for t in tasks:
        point = Path(t.out_dir)
        assert point.parent == out / POINTS
        s = json.loads((point / "summary.json").read_text())
        assert validate_summary(s) == []
        jsonschema.validate(s, load_schema(KIND_SCHEMAS["stability"]))
        assert (point / "stability.json").is_file() and (point / "eigenvalues.csv").is_file()
    # the same command again keeps both points; another creep reading runs them again
    _, again = _sweep([f"speed={speeds[0]:.4f}m/s,{speeds[1]:.4f}m/s"], out, fmu_dir, cluster)
    assert [r["resumed"] for r in again] == [True, True]
    _, other = _sweep([f"speed={speeds[0]:.4f}m/s"], out, fmu_dir, cluster, saturated=True)
    assert [r["resumed"] for r in other] == [False]
    s = json.loads((Path(tasks[0].out_dir) / "summary.json").read_text())
    assert s["creep"] == "saturated_tangent"


def test_a_vehicle_parameter_reaches_the_model_in_its_units(fmu_dir, system, cluster,
                                                           tmp_path):
    """vehicle.k_px in lb/in through the Vehicle FMU's overrides against the SI value set
    on the parameters directly; with a speed above the run schema's 100 m/s."""
    out = tmp_path / "kpx"
    _, records = _sweep(["vehicle.k_px=2e4lb/in", "speed=50m/s,110m/s"], out, fmu_dir, cluster)
    assert [r["status"] for r in records] == ["ok", "ok"]
    df = pd.read_csv(out / f"{TABLE}.csv")
    assert list(df.columns[1:3]) == ["vehicle.k_px", "vehicle.speed"]
    for row, V in zip(df.to_dict("records"), (50.0, 110.0), strict=True):
        m = _direct(system, "damper_removed", V, {"k_px": 2e4 * LBF / INCH})
        assert row["summary.damper_removed.least_damped_re_1_per_s"] == pytest.approx(
            m.eigenvalue.real, rel=1e-7)
        base = _direct(system, "damper_removed", V)
        assert abs(m.eigenvalue.real - base.eigenvalue.real) > 1e-3  # the parameter matters


def test_without_a_speed_each_point_gives_the_critical_speed_of_railcosim_stability(
        fmu_dir, cluster, tmp_path):
    k_sy = 2.5e4  # lb/ft (Table 1: 1.95e4)
    out = tmp_path / "ksy"
    _, records = _sweep([f"vehicle.k_sy={k_sy:g} lb/ft"], out, fmu_dir, cluster,
                        speeds="80..100 mph", n_speeds=3)
    assert records[0]["status"] == "ok", records
    row = pd.read_csv(out / f"{TABLE}.csv").iloc[0]
    direct = tmp_path / "direct"
    res = CliRunner().invoke(app, ["stability", str(DEMO), "--speeds", "80..100 mph",
                                   "--n-speeds", "3", "--no-plots", "--out", str(direct),
                                   "--fmu-dir", str(fmu_dir), "--vehicle-param",
                                   f"k_sy={k_sy * LBF / 0.3048}"])
    assert res.exit_code == 0, res.output
    data = json.loads((direct / "stability.json").read_text())
    assert pd.isna(row["summary.speed_m_s"]) and row["summary.n_speeds"] == 3
    for reading in DAMPER_READINGS:
        want = data[reading]["critical_speed_m_s"]
        got = row[f"summary.{reading}.critical_speed_m_s"]
        if want is None:
            assert pd.isna(got) and bool(row[f"summary.{reading}.stable"]) == (
                not data[reading]["unstable_at_every_speed"])
        else:
            assert got == pytest.approx(want, abs=0.02)  # Brent's xtol is 0.01 m/s
            assert row[f"summary.{reading}.critical_frequency_Hz"] == pytest.approx(
                data[reading]["frequency_Hz"], rel=1e-3)
    assert data["damper_removed"]["critical_speed_m_s"] is not None


def test_cli_table_note_and_a_failed_point_is_a_row(fmu_dir, cluster, tmp_path):
    out = tmp_path / "cli"
    res = CliRunner().invoke(app, [
        "sweep", str(DEMO), "--study", "stability", "--vary", "speed=30m/s",
        "--vary", "fmu.wheelrail.parameters.no_such_parameter=1,2", "--out", str(out),
        "--fmu-dir", str(fmu_dir), "--scheduler", cluster.scheduler_address, "-q"])
    assert res.exit_code == 1, res.output
    assert "curve track is not used" in res.output and "tangent track" in res.output
    assert "0 of 2 run(s) complete, 2 failed" in res.output
    df = pd.read_csv(out / f"{TABLE}.csv")
    assert list(df["status"]) == ["failed", "failed"]
    assert df["error"].str.contains("no_such_parameter").all()
    assert "Traceback" not in res.output

    out = tmp_path / "ok"
    res = CliRunner().invoke(app, [
        "sweep", str(DEMO), "--study", "stability", "--vary", "speed=30m/s", "--out", str(out),
        "--fmu-dir", str(fmu_dir), "--scheduler", cluster.scheduler_address, "-q"])
    assert res.exit_code == 0, res.output
    header = next(ln for ln in res.output.splitlines() if "vehicle.speed" in ln)
    assert "removed: Re [1/s]" in header and "in band: stable" in header


@pytest.mark.parametrize("args, message", [
    (["--vary", "speed=-5m/s,40m/s"], "speed '-5m/s' (-5 m/s): allowed > 0 m/s"),
    (["--vary", "speed=0m/s"], "allowed > 0 m/s"),
    (["--vary", "speed=40"], "missing unit"),
    (["--vary", "speed=balance"], "no balance speed"),
    (["--vary", "speed="], "empty range"),
    (["--vary", "track.degrees=5deg,10deg"], "track.degrees cannot change a stability point"),
    (["--vary", "curvature=5deg"], "tangent track"),
    (["--vary", "friction=0.2,0.3"], "--saturated-tangent"),
    (["--vary", "vehicle.k_pxx=1lb/ft"], "did you mean 'vehicle.k_px'"),
    (["--vary", "vehicle.k_px=-1lb/ft"], "--vary vehicle.k_px=-1lb/ft: override: k_px = -1.0"),
    (["--vary", "vehicle.k_px=1e5 kg"],
     "k_px needs a stiffness (allowed: N/m, lbf/ft, lbf/in, lb/ft, lb/in)"),
    (["--vary", "nope=1"], "unknown key 'nope'"),
    (["--vary", "speed=30m/s", "--vary", "vehicle.speed=40m/s"], "already varied"),
    (["--vary", "truck=conventional", "--speeds", "250..20 mph"], "empty"),
    (["--vary", "truck=conventional", "--n-speeds", "1"], "at least 2"),
    (["--vary", "speed=30m/s", "--speeds", "20..100 mph"], "leave them out"),
])
def test_bad_stability_sweep_exits_2_before_anything_runs(fmu_dir, tmp_path, args, message):
    out = tmp_path / "never"
    res = CliRunner().invoke(app, ["sweep", str(DEMO), "--study", "stability", "--out",
                                   str(out), "--fmu-dir", str(fmu_dir), *args])
    assert res.exit_code == 2, res.output
    assert message in res.output
    assert "Traceback" not in res.output
    assert not (out / POINTS).exists()


def test_stability_options_belong_to_the_stability_study(tmp_path):
    res = CliRunner().invoke(app, ["sweep", str(DEMO), "--vary", "spiral=25ft", "--out",
                                   str(tmp_path / "o"), "--speeds", "20..100 mph"])
    assert res.exit_code == 2 and "option(s) of --study stability" in res.output
