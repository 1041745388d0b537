"""Ctrl-C on ``railcosim run`` / ``reproduce``: SIGINT sent to a child process.

The child starts with SIGINT at its default disposition (a test runner started
in the background by a shell may ignore it, and the child would inherit that).
Moments are taken from the child's own progress lines, so the signal lands while
the master is stepping, not at a wall-clock guess.
"""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[2]
RAILCOSIM = Path(sys.executable).parent / "railcosim"
INTERRUPTED = re.compile(r"^railcosim run: interrupted at t = (?P<t>[0-9.e+-]+) s; "
                         r"partial results in (?P<dir>.+)/$")


def start(args: list[str], cwd: Path = REPO) -> subprocess.Popen:
    return subprocess.Popen([str(RAILCOSIM), *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def interrupt_at(proc: subprocess.Popen, marker: str, timeout: float = 120.0) -> list[str]:
    """Read stderr until a line containing ``marker``, send SIGINT, return the lines."""
    seen = []
    t0 = time.monotonic()
    for line in proc.stderr:  # type: ignore[union-attr]
        seen.append(line.rstrip("\n"))
        if marker in line:
            proc.send_signal(signal.SIGINT)
            break
        assert time.monotonic() - t0 < timeout, seen
    return seen


def finish(proc: subprocess.Popen, timeout: float = 120.0) -> tuple[int, str, list[str]]:
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out, err.splitlines()


def check_interrupted(rc: int, err: list[str], out_dir: Path, t_end: float) -> float:
    assert rc == 130, err
    m = INTERRUPTED.match(err[-1])
    assert m, err
    t = float(m["t"])
    assert 0.0 < t < t_end and Path(m["dir"]) == out_dir
    assert not any("Traceback" in line for line in err)
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["complete"] is False
    assert summary["error"] == f"interrupted at t = {m['t']} s"
    assert summary["t_reached_s"] == pytest.approx(t, rel=1e-5)
    df = pd.read_parquet(out_dir / "timeseries.parquet")
    assert df["t_s"].iloc[-1] == pytest.approx(t, rel=1e-5)
    assert not list(out_dir.glob(".*.part"))
    return t


@pytest.mark.parametrize("marker", ["(10 %)", "(50 %)"])
def test_sigint_on_run_stops_between_steps_and_writes_partial_results(
        fake_scenario_file, tmp_path, marker):
    t_end = 4.0
    out = tmp_path / "out"
    proc = start(["run", str(fake_scenario_file(t_end=t_end, decimation=10)), "--out",
                  str(out), "--no-plots"])
    seen = interrupt_at(proc, marker)
    rc, _, err = finish(proc)
    t = check_interrupted(rc, seen + err, out, t_end)
    fraction = float(marker.strip("(%)")) / 100.0
    assert t >= fraction * t_end  # stopped after the step that printed the marker


def test_sigint_on_the_reference_engine(tmp_path):
    if not (REPO / "build" / "fmus" / "Vehicle.fmu").is_file():
        pytest.skip("build/fmus not built (make build)")
    out = tmp_path / "ref"
    proc = start(["run", "scenarios/paper/conventional_new_aar.toml", "--engine", "reference",
                  "--set", "run.t_end=0.5s", "--out", str(out), "--no-plots"])
    seen = interrupt_at(proc, "(20 %)")
    rc, _, err = finish(proc)
    check_interrupted(rc, seen + err, out, 0.5)


def test_sigint_on_reproduce_keeps_the_table_and_no_partial_files(tmp_path):
    if not (REPO / "build" / "fmus" / "Vehicle.fmu").is_file():
        pytest.skip("build/fmus not built (make build)")
    out = tmp_path / "rep"
    proc = start(["reproduce", "--only", "conventional_new_aar,spiral_25ft", "--workers", "1",
                  "--out", str(out)])
    time.sleep(8.0)  # the cluster is up and the first run is stepping
    proc.send_signal(signal.SIGINT)
    rc, _, err = finish(proc)
    assert rc == 130, err
    assert re.match(r"^railcosim reproduce: interrupted with [0-2] of 2 run\(s\) finished; partial "
                    rf"results in {re.escape(str(out / 'runs.csv'))} \(the same command "
                    r"resumes\)$", err[-1]), err
    assert not any("Traceback" in line for line in err)
    table = pd.read_csv(out / "runs.csv")  # plain pandas reads it, even with no row
    assert list(table.columns[:2]) == ["run_id", "status"]
    assert not any(c.startswith("summary.timeseries_units") for c in table.columns)
    assert not list(out.rglob("*.part"))
