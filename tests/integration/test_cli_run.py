"""``railcosim run``: results, schema, exit codes and messages (fake FMUs)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from conftest import SWITCH_TIMES
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app
from railcosim.orchestrator.report.results import load_schema, validate_summary

runner = CliRunner()


def invoke(*args: str):
    return runner.invoke(app, list(args), catch_exceptions=False)


def test_run_writes_results_that_validate(fake_scenario_file, tmp_path):
    out = tmp_path / "out"
    res = invoke("run", str(fake_scenario_file(t_end=0.3)), "--out", str(out))
    assert res.exit_code == 0, res.output
    # 0.3 s is shorter than the 0.5 s steady window: the means are not called steady
    assert "leading outer wheel: lateral force mean over the 0.3 s run" in res.output
    assert "not a steady state" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert validate_summary(summary) == []
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.validate(summary, load_schema())
    assert summary["complete"] is True and summary["error"] is None
    assert summary["steps"]["mode_changes"] == 4
    for ws, t_switch in zip(summary["wheelsets"], SWITCH_TIMES, strict=True):
        assert ws["first_two_point_time_s"] == pytest.approx(t_switch, abs=1e-5)
        assert ws["two_point_intervals_s"][0][1] == pytest.approx(0.3)
    df = pd.read_parquet(out / "timeseries.parquet")
    assert df["t_s"].iloc[0] == 0.0 and df["t_s"].iloc[-1] == pytest.approx(0.3)
    assert {"vehicle.y_ws[1]", "wheelrail.mode[4]", "track.kappa[7]"} <= set(df.columns)
    # leading outer wheel of a left-hand curve: wheelset 1, right wheel
    lo = summary["leading_outer_wheel"]
    f = df["wheelrail.F_rail_R[1]"].to_numpy()
    assert lo["lateral_force_peak_N"] == pytest.approx(np.max(np.abs(f)))
    for png in ("lateral.png", "aoa.png", "lateral_force.png", "work.png"):
        assert (out / png).stat().st_size > 1000
    assert not list(out.glob("*.part")) and not list(out.glob(".*"))


def test_set_override_and_decimation(fake_scenario_file, tmp_path):
    out = tmp_path / "out"
    res = invoke("run", str(fake_scenario_file(t_end=0.3)), "--out", str(out),
                 "--set", "output.decimation=20", "--set", 'run.t_end="0.2 s"', "--no-plots")
    assert res.exit_code == 0, res.output
    df = pd.read_parquet(out / "timeseries.parquet")
    assert df["t_s"].iloc[-1] == pytest.approx(0.2)
    assert len(df) < 30
    assert not (out / "lateral.png").exists()


def test_fmu_failure_mid_run_writes_incomplete_results(fake_scenario_file, tmp_path):
    out = tmp_path / "out"
    (out).mkdir()
    (out / "summary.json").write_text('{"complete": true}')  # an earlier run's summary
    res = invoke("run", str(fake_scenario_file(t_end=0.3, fail_time=0.1)), "--out", str(out))
    assert res.exit_code == 1
    assert "vehicle: fmi2DoStep" in res.output and "fail_time" in res.output
    assert "so these means are not a steady state" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert "fmi2DoStep" in summary["error"]
    assert validate_summary(summary) == []
    df = pd.read_parquet(out / "timeseries.parquet")
    assert 0.09 < df["t_s"].iloc[-1] <= 0.1
    assert summary["wheelsets"][0]["first_two_point_time_s"] == pytest.approx(
        SWITCH_TIMES[0], abs=1e-5)
    assert not list(out.glob("*.part"))


def test_bad_scenario_gives_every_problem_and_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[track]\nspirl = "150 ft"\ndegrees = "10 deg"\nsuperelevation = 6\n'
                   '[vehicle]\nspeed = "450 ft/s"\ntruck = "conventional"\n'
                   '[contact]\nprofile = "new_aar"\n[run]\nt_end = "6 s"\n')
    res = invoke("run", str(bad), "--out", str(tmp_path / "o"))
    assert res.exit_code == 2
    assert "bad.toml" in res.output
    assert "unknown key 'spirl'; did you mean 'spiral'?" in res.output
    assert "track.superelevation = 6: missing unit" in res.output
    assert "vehicle.speed" in res.output and "out of range" in res.output
    assert not (tmp_path / "o" / "summary.json").exists()


def test_bad_wear_coefficients_exit_2_before_any_run(tmp_path, fake_scenario_file):
    coef = tmp_path / "coef.toml"
    coef.write_text("[wear]\nk_mild = 5.3\n[rcf]\nonset = 80.0\npeak_at = 65.0\n")
    for value, said in ((str(coef), f"{coef}: rcf.peak_at = 65 must exceed rcf.onset = 80"),
                        ("usfd_r9t", "unknown coefficient set 'usfd_r9t'")):
        res = invoke("run", str(fake_scenario_file()), "--out", str(tmp_path / "o"),
                     "--set", f'wear.coefficients="{value}"')
        assert res.exit_code == 2, res.output
        assert "wear.coefficients" in res.output and said in res.output
        assert not (tmp_path / "o").exists()


def test_bad_set_and_missing_file(tmp_path, fake_scenario_file):
    res = invoke("run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o"))
    assert res.exit_code == 2 and "no such scenario file" in res.output
    res = invoke("run", str(fake_scenario_file()), "--out", str(tmp_path / "o"),
                 "--set", "vehicle.sped=3")
    assert res.exit_code == 2 and "did you mean 'speed'?" in res.output
    res = invoke("run", str(fake_scenario_file()), "--out", str(tmp_path / "o"), "--set", "x")
    assert res.exit_code == 2 and "expected key=value" in res.output


def test_missing_fmu_exit_2(tmp_path, fake_scenario_file):
    path = fake_scenario_file()
    res = invoke("run", str(path), "--out", str(tmp_path / "o"),
                 "--set", f'fmu.vehicle.path="{tmp_path / "Gone.fmu"}"')
    assert res.exit_code == 2
    assert "Gone.fmu does not exist" in res.output


def test_demo_prints_the_table_beside_the_papers_values(fake_fmus, tmp_path):
    out = tmp_path / "demo"
    res = invoke("demo", "--out", str(out), "--set", 'run.t_end="0.1 s"',
                 *[a for role, path in fake_fmus.items()
                   for a in ("--set", f'fmu.{role}.path="{path}"')])
    assert res.exit_code == 0, res.output
    assert "4520 lb" in res.output and "5270 lb" in res.output
    assert "87 ft*lb/ft" in res.output and "93 ft*lb/ft" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "conventional_new_aar" and summary["complete"]


def test_unwritable_output_folder_exit_2(fake_scenario_file, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    res = invoke("run", str(fake_scenario_file()), "--out", str(blocker / "out"))
    assert res.exit_code == 2, res.output
    assert res.output.strip() == (f"railcosim run: --out {blocker / 'out'}: cannot create the "
                                  f"folder {blocker / 'out'}: Not a directory")
