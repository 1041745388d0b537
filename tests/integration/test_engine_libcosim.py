"""``railcosim run --engine libcosim``: libcosim's own master on the scenario's SSP package.

Fast tier: the fake system (fake Vehicle and WheelRail, the real Track), whose
switching instants are known in closed form (conftest.SWITCH_TIMES), run by
libcosim at its fixed step of 0.5 ms: the same results files and a summary that
validates, the contact-mode changes one step after the known instants, and
the summary's figures computed from libcosim's record as for railcosim's runs.
The demo scenario against railcosim's master is in test_generic_masters.py (slow).
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from conftest import SWITCH_TIMES
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app
from railcosim.orchestrator.report.results import load_schema, validate_summary

H = 0.5e-3  # libcosim's step (the scenario's policy is not 'fixed')


def test_libcosim_engine_writes_the_same_results(fake_scenario_file, tmp_path):
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["run", str(fake_scenario_file(t_end=0.3, decimation=7)),
                                   "--engine", "libcosim", "--out", str(out), "-q"],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert validate_summary(summary) == []
    jsonschema = pytest.importorskip("jsonschema")
    jsonschema.validate(summary, load_schema())
    assert summary["complete"] is True
    st = summary["steps"]
    assert st["accepted"] == round(0.3 / H) and st["rejected"] == 0
    assert st["min_step_s"] == st["max_step_s"] == pytest.approx(H)
    # every mode change found one step after the first step ending past the known
    # instant: libcosim's observer reads an output right after the FMU's step, before
    # that step's transfer, so an output with feedthrough (the contact mode depends on
    # y_ws) carries the inputs of the previous communication point
    assert st["mode_changes"] == 4
    for ws, t_switch in zip(summary["wheelsets"], SWITCH_TIMES, strict=True):
        t_first = ws["first_two_point_time_s"]
        assert H - 1e-12 <= t_first - t_switch < 2 * H + 1e-12
    df = pd.read_parquet(out / "timeseries.parquet")
    # every 7th step, each mode change, and the end point
    assert df["t_s"].iloc[-1] == pytest.approx(0.3)
    assert len(df) <= round(0.3 / H) // 7 + 4 + 1
    assert {"vehicle.y_ws[1]", "wheelrail.mode[4]", "track.kappa[7]"} <= set(df.columns)
    assert np.all(np.diff(df["t_s"]) > 0)
    for png in ("lateral.png", "lateral_force.png", "work.png"):
        assert (out / png).stat().st_size > 1000
    assert (out / "events.json").is_file()


def test_libcosim_engine_runs_an_ssp_package_as_it_is(fake_scenario_file, tmp_path):
    ssp = tmp_path / "fake.ssp"
    res = CliRunner().invoke(app, ["export-ssp", str(fake_scenario_file(t_end=0.1)),
                                   "-o", str(ssp)], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(app, ["run", str(ssp), "--engine", "libcosim",
                                   "--out", str(tmp_path / "out"), "-q", "--no-plots"],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["complete"] and summary["steps"]["accepted"] == round(0.1 / H)
    assert summary["wheelsets"][0]["first_two_point_time_s"] == pytest.approx(
        SWITCH_TIMES[0], abs=2 * H)


def test_an_fmu_failing_mid_run_gives_incomplete_results_and_its_message(
        fake_scenario_file, tmp_path):
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["run", str(fake_scenario_file(t_end=0.3, fail_time=0.1)),
                                   "--engine", "libcosim", "--out", str(out), "-q",
                                   "--no-plots"], catch_exceptions=False)
    assert res.exit_code == 1, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False
    assert "libcosim: step" in summary["error"] and "failed" in summary["error"]
    df = pd.read_parquet(out / "timeseries.parquet")
    assert 0.09 < df["t_s"].iloc[-1] <= 0.1 + 1e-9


def test_the_demo_under_libcosim_writes_a_summary_that_validates(fmu_path, tmp_path):
    from pathlib import Path

    from railcosim.orchestrator.report.results import write_results
    from railcosim.orchestrator.study.runner import run_scenario
    from railcosim.orchestrator.study.scenario import load_scenario

    repo = Path(__file__).resolve().parents[2]
    sc = load_scenario(repo / "scenarios/paper/conventional_new_aar.toml",
                       {"run.t_end": '"0.05 s"', "run.engine": '"libcosim"'})
    sc = sc.with_updates(fmu_paths={"track": fmu_path("Track"),
                                    "wheelrail": fmu_path("WheelRail"),
                                    "vehicle": fmu_path("Vehicle")})
    result = run_scenario(sc)
    assert result.complete, result.error
    write_results(result, tmp_path / "out", plots=False)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert validate_summary(summary) == []
    assert summary["steps"]["accepted"] == round(0.05 / H)
    df = pd.read_parquet(tmp_path / "out" / "timeseries.parquet")
    for side in "LR":
        for i in range(1, 5):
            assert np.all(np.isfinite(df[f"wheelrail.Y_{side}[{i}]"]))
    # the peak over every step, the columns every 4th (the demo's decimation)
    lo = summary["leading_outer_wheel"]
    assert sc.decimation > 1 and len(df) < summary["steps"]["accepted"]
    assert lo["lateral_force_peak_N"] >= float(np.max(np.abs(df["wheelrail.Y_R[1]"])))


def test_ctrl_c_stops_libcosim_between_steps_and_keeps_the_results(fake_scenario_file,
                                                                    tmp_path, monkeypatch):
    # the first SIGINT only sets the flag the driver polls between libcosim's steps
    # (orchestrator/interrupt.py); here the flag comes up after 120 polls
    from railcosim.orchestrator import interrupt

    polls = {"n": 0}

    def requested() -> bool:
        polls["n"] += 1
        return polls["n"] > 120

    monkeypatch.setattr(interrupt, "requested", requested)
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["run", str(fake_scenario_file(t_end=0.3)), "--engine",
                                   "libcosim", "--out", str(out), "-q"])
    assert res.exit_code == interrupt.EXIT_INTERRUPTED, res.output
    assert "interrupted at t = " in res.output and "partial results in" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["error"].startswith("interrupted at t = ")
    assert 0.0 < summary["t_reached_s"] < 0.3
    assert validate_summary(summary) == []


def test_libcosim_reports_its_own_time_to_progress_observers(fake_scenario_file, tmp_path):
    """The progress of a libcosim run is libcosim's simulation time (its execution status),
    so a bar or a log line moves with the run: the last report is the end time. Off a
    terminal the command prints the plain progress lines."""
    from types import SimpleNamespace

    from railcosim.orchestrator.study.runner import run_scenario
    from railcosim.orchestrator.study.scenario import load_scenario

    times: list[float] = []
    sc = load_scenario(fake_scenario_file(t_end=0.3))
    result = run_scenario(sc, engine="libcosim",
                          observers=[SimpleNamespace(on_time=times.append)])
    assert result.complete and times, times
    assert times == sorted(times) and times[-1] == pytest.approx(0.3, abs=1e-9)
    res = CliRunner().invoke(app, ["run", str(fake_scenario_file(t_end=0.3)), "--engine",
                                   "libcosim", "--out", str(tmp_path / "o")],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert "fake: t = 0.300 of 0.300 s (100 %)" in res.output, res.output
