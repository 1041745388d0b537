"""Sweeps and ``reproduce`` on a local two-worker Dask cluster, with a fake run function.

The fake (tests/fakes/fake_runs.py) writes schema-valid summaries without FMUs,
or fails on purpose by friction coefficient: incomplete run, RailcosimError,
an unexpected exception, a worker that dies. It is shipped to the workers by
value (cloudpickle), so the workers need not import the tests folder.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cloudpickle
import fake_runs
import pandas as pd
import pytest
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app
from railcosim.orchestrator.report.results import validate_summary
from railcosim.orchestrator.study.reproduce import reproduce
from railcosim.orchestrator.study.sweep import execute
from railcosim.orchestrator.study.sweep_grid import build_grid, run_id

REPO = Path(__file__).resolve().parents[2]
BASE = REPO / "scenarios" / "paper" / "spiral_25ft.toml"
cloudpickle.register_pickle_by_value(fake_runs)


@pytest.fixture
def scenario(tmp_path: Path) -> Path:
    p = tmp_path / "base.toml"
    shutil.copy(BASE, p)
    return p


def sweep(scenario, vary, out, cluster=None, **kw):
    tasks = build_grid(scenario, vary, out)
    sched = cluster.scheduler_address if cluster is not None else None
    return tasks, execute(tasks, out, scheduler=sched, workers=None if sched else 2,
                          run_fn=fake_runs.fake_run, **kw)


def test_two_runs_write_rows_and_their_own_results(scenario, tmp_path, cluster):
    out = tmp_path / "sw"
    tasks, records = sweep(scenario, ["track.spiral=25ft,50ft"], out, cluster)
    assert [r["status"] for r in records] == ["ok", "ok"]
    assert records[1]["scenario"]["spiral_length_m"] == pytest.approx(50 * 0.3048)
    assert [t.run_id for t in tasks] == [run_id({"track.spiral": "25ft"}),
                                         run_id({"track.spiral": "50ft"})]
    for t in tasks:
        s = json.loads((Path(t.out_dir) / "summary.json").read_text())
        assert validate_summary(s) == []
        assert (Path(t.out_dir) / "run.json").is_file()
    df = pd.read_parquet(out / "sweep.parquet")
    csv = pd.read_csv(out / "sweep.csv")
    assert list(df["run_id"]) == list(csv["run_id"]) == [t.run_id for t in tasks]
    assert list(df["track.spiral"]) == ["25ft", "50ft"]
    assert list(df["status"]) == ["ok", "ok"]
    # the fake's steady force is 4000 lb + spiral length in ft; flattened into the row
    lb = df["summary.leading_outer_wheel.lateral_force_steady_N"] / fake_runs.LBF_N
    assert lb.round(6).tolist() == [4025.0, 4050.0]
    assert "summary.wheelsets.1.max_abs_lateral_m" in df.columns
    assert df["wall_time_s"].notna().all()


def test_resume_after_an_interrupted_sweep(scenario, tmp_path, cluster):
    """Interrupt the client after the first run; the re-run skips it and runs the other."""
    out = tmp_path / "sw"

    def interrupt(rec, done, total):
        if done == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        # own LocalCluster: closing it on the interrupt kills the slow run mid-way
        sweep(scenario, ["contact.friction=0.3,0.15"], out, on_record=interrupt)
    fast = out / "runs" / run_id({"contact.friction": "0.3"})
    slow = out / "runs" / run_id({"contact.friction": "0.15"})
    assert fake_runs.calls(fast) == 1
    rows = pd.read_csv(out / "sweep.csv")  # the table holds what had finished
    assert list(rows["status"]) == ["ok"]
    # closing the cluster may let the slow run finish; make it the run that was cut
    # short (results.py writes summary.json last, so "no summary" is what a kill leaves)
    (slow / "summary.json").unlink(missing_ok=True)

    tasks, records = sweep(scenario, ["contact.friction=0.3,0.15"], out, cluster)
    assert [r["status"] for r in records] == ["ok", "ok"]
    assert [r["resumed"] for r in records] == [True, False]
    assert fake_runs.calls(fast) == 1  # kept, not run again
    assert (slow / "summary.json").is_file()
    assert len(pd.read_parquet(out / "sweep.parquet")) == 2
    # an edited scenario (or rebuilt FMUs) changes the inputs: nothing is kept
    scenario.write_text(scenario.read_text() + "\n# edited\n")
    _, records = sweep(scenario, ["contact.friction=0.3,0.15"], out, cluster)
    assert [r["resumed"] for r in records] == [False, False]
    assert fake_runs.calls(fast) == 2


def test_failed_runs_are_rows_with_their_error_and_do_not_stop_others(scenario, tmp_path,
                                                                      cluster):
    out = tmp_path / "sw"
    tasks, records = sweep(scenario, ["contact.friction=0.3,0.11,0.12,0.13"], out, cluster)
    by = {r["params"]["contact.friction"]: r for r in records}
    assert by["0.3"]["status"] == "ok" and by["0.3"]["error"] is None
    assert by["0.11"]["status"] == "failed"
    assert "WheelRail diverged at t = 0.2 s" in by["0.11"]["error"]
    assert by["0.12"]["status"] == "failed"
    assert by["0.12"]["error"].startswith("CoSimulationError: fake: Vehicle fmi2DoStep")
    assert by["0.12"]["attempts"] == 1  # a RailcosimError is final, not retried
    assert by["0.13"]["status"] == "failed"
    assert "retried once" in by["0.13"]["error"] and "RuntimeError" in by["0.13"]["error"]
    assert by["0.13"]["attempts"] == 2
    df = pd.read_csv(out / "sweep.csv")
    assert list(df["status"]) == ["ok", "failed", "failed", "failed"]
    assert df["error"].isna().tolist() == [True, False, False, False]
    rec = json.loads((Path(tasks[3].out_dir) / "run.json").read_text())
    assert rec["status"] == "failed"
    # failed runs are run again on resume; the complete one is kept
    _, again = sweep(scenario, ["contact.friction=0.3,0.11,0.12,0.13"], out, cluster)
    assert [r["resumed"] for r in again] == [True, False, False, False]


def test_worker_death_is_retried_once_then_recorded(scenario, tmp_path, cluster):
    out = tmp_path / "sw"
    tasks, records = sweep(scenario, ["contact.friction=0.14,0.3"], out, cluster)
    dead, ok = records
    assert ok["status"] == "ok"
    assert dead["status"] == "failed" and dead["worker_died"] is True
    assert dead["attempts"] == 2
    assert "worker died" in dead["error"] and "KilledWorker" in dead["error"]
    assert fake_runs.calls(Path(tasks[0].out_dir)) == 2


def test_reproduce_runs_the_paper_scenarios_and_writes_the_report(tmp_path, cluster):
    out = tmp_path / "rep"
    rep = reproduce(out, scheduler=cluster.scheduler_address, only=["*_new_aar"],
                    run_fn=fake_runs.fake_run)
    assert sorted(r["run_id"] for r in rep.records) == [
        "conventional_new_aar", "forced_steered_new_aar", "self_steered_new_aar"]
    assert (out / "runs.parquet").is_file() and (out / "runs.csv").is_file()
    md = rep.report_md.read_text()
    assert "## Tables 3 and 4" in md and "Total wall time" in md
    assert "data:image/png;base64," in rep.report_html.read_text()
    meta = json.loads((out / "reproduce.json").read_text())
    assert meta["elapsed_s"] > 0 and len(meta["runs"]) == 3


@pytest.mark.parametrize("vary, message", [
    (["track.spirl=25ft,50ft"], "did you mean 'track.spiral'"),
    (["spiral="], "empty range"),
    (["track.spiral=25ft,,50ft"], "empty value"),
    (["track.spiral=25ft,25ft"], "repeated value"),
    (["track.spiral=-5ft,25ft"], "out of range"),
    (["contact.friction=0.2,abc"], "expected a number"),
    (["track.spiral"], "expected key=v1,v2"),
])
def test_bad_sweep_fails_before_anything_runs(scenario, tmp_path, vary, message):
    out = tmp_path / "never"
    args = ["sweep", str(scenario), "--out", str(out)]
    for v in vary:
        args += ["--vary", v]
    res = CliRunner().invoke(app, args, catch_exceptions=False)
    assert res.exit_code == 2
    assert message in res.output
    assert not out.exists()


def test_workers_and_scheduler_are_exclusive(scenario, tmp_path):
    res = CliRunner().invoke(app, ["sweep", str(scenario), "--vary", "spiral=25ft", "--out",
                                   str(tmp_path / "o"), "--workers", "2", "--scheduler",
                                   "tcp://127.0.0.1:1"])
    assert res.exit_code == 2 and "not both" in res.output


def test_sweep_cli_on_a_scheduler_records_bad_runs(scenario, tmp_path, cluster):
    """The CLI with the real run function: a missing FMU fails each run, before stepping."""
    out = tmp_path / "cli"
    res = CliRunner().invoke(app, ["sweep", str(scenario), "--vary", "spiral=25ft,50ft",
                                   "--set", "fmu.vehicle.path=/nonexistent/Vehicle.fmu",
                                   "--out", str(out), "--scheduler", cluster.scheduler_address],
                             catch_exceptions=False)
    assert res.exit_code == 1, res.output
    assert "0 of 2 run(s) complete, 2 failed" in res.output
    df = pd.read_csv(out / "sweep.csv")
    assert list(df["status"]) == ["failed", "failed"]
    assert df["error"].str.contains("Vehicle.fmu").all(), df["error"].tolist()
