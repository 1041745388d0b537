"""The real ``railcosim reproduce`` on one paper run with the built FMUs (slow)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FMUS = REPO / "build" / "fmus"


@pytest.mark.slow
def test_reproduce_conventional_new_aar(tmp_path):
    if not all((FMUS / f"{n}.fmu").is_file() for n in ("Track", "WheelRail", "Vehicle")):
        pytest.skip("build/fmus/ has not all three FMUs (make build)")
    exe = Path(sys.executable).with_name("railcosim")
    out = tmp_path / "rep"
    proc = subprocess.run([str(exe), "reproduce", "--out", str(out), "--only",
                           "conventional_new_aar", "--workers", "1"], cwd=REPO,
                          capture_output=True, text=True, timeout=1800,
                          env={**os.environ, "PYTHONUNBUFFERED": "1"})
    # the physics may still be off: whatever the run gives, the report must say it
    assert proc.returncode in (0, 1), proc.stdout + proc.stderr
    assert "wall time per run:" in proc.stdout and "total wall time" in proc.stdout
    md = (out / "report.md").read_text()
    assert "## Tables 3 and 4" in md and "conventional_new_aar" in md
    record = json.loads((out / "runs" / "conventional_new_aar" / "run.json").read_text())
    assert record["status"] in ("ok", "failed")
    if record["status"] == "failed":
        assert record["error"] and record["error"] in md
    else:
        assert "| conventional | lateral force | missing" not in md


MAIN_RUNS = [f"{t}_{p}" for t in ("conventional", "self_steered", "forced_steered")
             for p in ("new_aar", "heumann")]


@pytest.mark.slow
@pytest.mark.xfail(reason="issue 6 open: on new AAR the self-steered truck comes out above "
                   "the conventional one (docs/calibration.md)", strict=False)
def test_paper_orderings_hold_on_the_main_runs(tmp_path):
    """Issue 6 target: the paper's orderings on the six main runs (a physics acceptance test)."""
    if not all((FMUS / f"{n}.fmu").is_file() for n in ("Track", "WheelRail", "Vehicle")):
        pytest.skip("build/fmus/ has not all three FMUs (make build)")
    from railcosim.orchestrator.report.scoring import collect_runs, main_values, ordering_checks
    from railcosim.orchestrator.study.reproduce import reproduce

    out = tmp_path / "main"
    rep = reproduce(out, only=MAIN_RUNS)
    failed = [f"{r['run_id']}: {r['error']}" for r in rep.records if r["status"] != "ok"]
    assert not failed, "\n".join(failed)
    checks = ordering_checks(main_values(collect_runs(out)))
    bad = [f"{c.name}: {c.ours} ({c.detail})" for c in checks if c.ours != "holds"]
    assert not bad, f"see {rep.report_md}:\n" + "\n".join(bad)
