"""The reproduction report on a small fixture of fake results (hand-computed expectations).

Fixture: every main run gives exactly the paper's value (the chosen reading for
the two misprints) except conventional/new AAR force (steady +10 %, peak +30 %)
and self-steered/Heumann work (steady -50 %); curvature and spiral runs; one
failed run and one whose worker died.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fakes"))

from fake_runs import LBF_N, fake_summary, write_summary  # noqa: E402

from railcosim.orchestrator.report import document  # noqa: E402
from railcosim.orchestrator.report import paper_targets as pt  # noqa: E402
from railcosim.orchestrator.report import scoring as report  # noqa: E402
from railcosim.orchestrator.report.results import validate_summary  # noqa: E402

FT = 0.3048
PNG_1x1 = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010806000000"
                        "1f15c4890000000d49444154789c6360000002000154a24f5d0000000049454e44ae"
                        "426082")
PERTURB = {("conventional", "new_aar", "force"): (1.10, 1.30),
           ("self_steered", "heumann", "work"): (0.5, 1.0)}


def radius(deg: float) -> float:
    return 50 * FT / math.sin(math.radians(deg) / 2)


def _values(truck, profile, q):
    row = pt.paper_row(truck, profile, pt.QUANTITIES[0 if q == "force" else 1])
    s, p = pt.judged_values(row)
    fs, fp = PERTURB.get((truck, profile, q), (1.0, 1.0))
    return s * fs, p * fp


def _run(base: Path, rid: str, summary: dict | None, record: dict | None = None) -> Path:
    d = base / "runs" / rid
    d.mkdir(parents=True)
    if summary is not None:
        assert validate_summary(summary) == []
        write_summary(d, summary)
    if record is not None:
        (d / "run.json").write_text(json.dumps(record))
    return d


def _timeseries(d: Path, scale: float) -> None:
    t = np.linspace(0.0, 2.0, 201)
    pd.DataFrame({"t_s": t, "wheelrail.Y_R[1]": scale * 20e3 * np.tanh(t),
                  "vehicle.psi_ws[1]": -0.008 * np.tanh(t),
                  "wheelrail.W_R[1]": scale * 400 * np.tanh(t)}).to_parquet(
        d / "timeseries.parquet")
    (d / "events.json").write_text(json.dumps({"mode_changes": [
        {"t_s": 0.5, "t_left_s": 0.49, "wheelset": 1, "old": 0, "new": 2}], "rejections": []}))


@pytest.fixture
def fixture_dir(tmp_path: Path) -> Path:
    out = tmp_path / "rep"
    for truck in pt.TRUCKS:
        for profile in pt.PROFILES:
            rid = f"{truck}_{profile}"
            s = fake_summary(rid, truck, profile, force_lb=_values(truck, profile, "force"),
                             work_ftlb_ft=_values(truck, profile, "work"),
                             radius_m=radius(10.0), wall_time_s=10.0)
            d = _run(out, rid, s, {"run_id": rid, "status": "ok", "error": None,
                                   "wall_time_s": 11.0, "attempts": 1})
            if profile == "new_aar" and truck != "self_steered":
                _timeseries(d, 1.0 if truck == "conventional" else 0.7)
    (out / "runs" / "conventional_new_aar" / "lateral.png").write_bytes(PNG_1x1)
    for deg in (2.5, 5.0, 10.0):
        rid = f"curvature_{str(deg).replace('.', 'p').replace('p0', '')}deg"
        _run(out, rid, fake_summary(rid, force_lb=(1000 * deg, 1200 * deg),
                                    work_ftlb_ft=(5 * deg, 6 * deg), radius_m=radius(deg)))
    for ft in (25, 50):
        rid = f"spiral_{ft}ft"
        _run(out, rid, fake_summary(rid, force_lb=(4600, 6000 - 4 * ft), spiral_m=ft * FT,
                                    radius_m=radius(10.0)))
    _run(out, "spiral_100ft", fake_summary("spiral_100ft", force_lb=None, work_ftlb_ft=None,
                                           spiral_m=100 * FT, complete=False,
                                           error="CoSimulationError: Vehicle diverged"),
         {"run_id": "spiral_100ft", "status": "failed",
          "error": "CoSimulationError: Vehicle diverged", "wall_time_s": 3.0, "attempts": 1})
    _run(out, "spiral_200ft", None,
         {"run_id": "spiral_200ft", "status": "failed", "worker_died": True, "attempts": 2,
          "scenario": {"spiral_length_m": 200 * FT, "curve_radius_m": radius(10.0)},
          "error": "worker died while running this scenario (2 attempt(s); retried once, then "
                   "given up): KilledWorker: ...", "wall_time_s": None})
    return out


def test_unit_conversion_of_the_summary():
    s = fake_summary("x", force_lb=(1000.0, 2000.0), work_ftlb_ft=(50.0, 60.0))
    v = report.figures_of_merit(s)
    assert v == pytest.approx({"force_steady": 1000.0, "force_peak": 2000.0,
                               "work_steady": 50.0, "work_peak": 60.0}, rel=1e-14)
    s["leading_outer_wheel"]["lateral_force_steady_N"] = 4448.2216152605
    s["leading_outer_wheel"]["work_peak_J_per_m"] = 4.4482216152605
    v = report.figures_of_merit(s)
    assert v["force_steady"] == pytest.approx(1000.0, rel=1e-15)
    assert v["work_peak"] == pytest.approx(1.0, rel=1e-15)
    assert report.degrees_of_curvature(radius(10.0)) == pytest.approx(10.0, rel=1e-12)
    assert LBF_N == pt.LBF_N


def test_percent_differences_verdicts_and_score(fixture_dir):
    runs = report.collect_runs(fixture_dir)
    rows = report.target_rows(report.main_values(runs))
    assert len(rows) == 12 + 4  # each misprinted row followed by its two readings
    conv = next(r for r in rows if (r.truck, r.profile, r.quantity) ==
                ("conventional", "new_aar", "flanging_wheel_lateral_force"))
    assert conv.ours_steady == pytest.approx(4972.0)
    assert conv.diff_steady == pytest.approx(10.0)
    assert conv.diff_peak == pytest.approx(30.0)
    assert conv.ours_increase == pytest.approx(100 * (5270 * 1.3 / (4520 * 1.1) - 1))
    assert (conv.verdict("steady"), conv.verdict("peak")) == ("pass", "FAIL")
    passed, n, misses = report.score(rows)
    assert (passed, n) == (22, 24)
    assert misses == [
        "conventional, new AAR, lateral force, peak: ours 6851 vs paper 5270 lb (+30.0%)",
        "self-steered, Heumann, contact work, steady: ours 28.0 vs paper 56.0 ft*lb/ft (-50.0%)",
    ]


def test_misprints_flagged_and_judged_on_the_chosen_reading(fixture_dir):
    rows = report.target_rows(report.main_values(report.collect_runs(fixture_dir)))
    forced = [r for r in rows if (r.truck, r.profile, r.quantity) ==
              ("forced_steered", "new_aar", "flanging_wheel_lateral_force")]
    printed, chosen, other = forced
    assert printed.misprint and not printed.judged
    assert printed.diff_steady == pytest.approx(100 * (4310 / 1.24 / 3680 - 1))  # -5.5 %
    assert chosen.judged and chosen.label.endswith("(chosen)")
    assert chosen.paper_steady == pytest.approx(3475.806, abs=1e-3)
    assert chosen.diff_steady == pytest.approx(0.0, abs=1e-9)
    assert not other.judged and other.paper_peak == pytest.approx(4563.2)
    assert other.diff_peak == pytest.approx(100 * (4310 / 4563.2 - 1))
    heu = [r for r in rows if (r.truck, r.profile, r.quantity) ==
           ("conventional", "heumann", "flanging_wheel_lateral_force")]
    assert [r.judged for r in heu] == [False, True, False]
    assert heu[1].paper_steady == pytest.approx(4950 / 1.22)
    assert heu[0].diff_steady == pytest.approx(100 * (4950 / 1.22 / 4950 - 1))  # -18.0 %


def test_ordering_checks(fixture_dir):
    checks = report.ordering_checks(report.main_values(report.collect_runs(fixture_dir)))
    assert len(checks) == 8 + 6 + 4
    assert all(c.paper == "holds" for c in checks)  # the paper's own table (chosen readings)
    failing = sorted(c.name for c in checks if c.ours == "fails")
    assert failing == ["Heumann: forced-steered has the largest percent increase of work",
                       "new AAR: forced-steered has the largest percent increase of force"]
    assert sum(c.ours == "holds" for c in checks) == 16
    by = {c.name: c for c in checks}
    assert by["new AAR: peak force forced < self-steered < conventional"].detail == \
        "forced 4310 < self 5090 < conv 6851"
    assert by["self-steered: steady work Heumann < new AAR"].detail == \
        "Heumann 28.0 < new AAR 67.0"
    runs = report.collect_runs(fixture_dir)
    values = report.main_values(runs)
    values[("conventional", "new_aar")]["force_peak"] = 5000.0
    by = {c.name: c for c in report.ordering_checks(values)}
    c = by["new AAR: peak force forced < self-steered < conventional"]
    assert (c.ours, c.detail) == ("fails", "forced 4310 < self 5090 >= conv 5000")


def test_ordering_checks_are_na_when_a_run_is_missing(fixture_dir):
    runs = report.collect_runs(fixture_dir)
    del runs["self_steered_heumann"]
    checks = {c.name: c.ours for c in report.ordering_checks(report.main_values(runs))}
    assert checks["Heumann: steady force forced < self-steered < conventional"] == "n/a"
    assert checks["self-steered: peak work Heumann < new AAR"] == "n/a"
    assert checks["new AAR: peak force forced < self-steered < conventional"] == "holds"


def test_report_files(fixture_dir):
    md_path, html_path = document.write_report(fixture_dir, meta={"elapsed_s": 123.4,
                                                                "cluster": "LocalCluster, 2"})
    md = md_path.read_text()
    assert "**22 of 24** published numbers" in md
    assert "**16 of 18** ordering checks hold" in md
    assert "Total wall time of `railcosim reproduce`: **123.4 s**" in md
    assert ("| conventional | lateral force | 4972 | 4520 | +10.0% | 6851 | 5270 | +30.0% | "
            "+37.8% | +17% | pass | FAIL |") in md
    assert "| forced-steered | lateral force† | 3476 | 3680† | -5.5% |" in md
    assert "reading: peak as printed, steady = 4310/1.24 (chosen)" in md
    assert "not judged" in md
    # curvature and spiral studies
    assert "| curvature_2p5deg | 2.50 | 45.0 | 2500 | 3000 | +20.0% | 12.5 | 15.0 | ok |" in md
    assert "| spiral_25ft | 25 | 4600 | 5900 | +28.3% | ok |" in md
    assert "| conventional_new_aar | 150 | 4972 | 6851 |" in md  # the 150 ft point
    assert "| spiral_100ft | 100 | missing | missing | n/a | failed |" in md
    assert "| spiral_200ft | 200 | missing | missing | n/a | failed |" in md  # from run.json
    assert (fixture_dir / "figures" / "spiral_study.png").is_file()
    assert (fixture_dir / "figures" / "comparison_new_aar.png").is_file()
    assert "no time histories to compare" in md  # Heumann runs have no timeseries
    assert "![conventional_new_aar: wheelset lateral excursions](runs/conventional_new_aar/" \
           "lateral.png)" in md
    # failures named, worker death named
    assert "**spiral_200ft** (its worker died; retried once, then given up):" in md
    assert "CoSimulationError: Vehicle diverged" in md
    assert "Sum of run wall times" in md
    html = html_path.read_text()
    assert html.count("data:image/png;base64,") == 3  # 2 figures + the run's lateral.png
    assert 'src="runs/' not in html and 'src="figures/' not in html
    assert '<td class="fail">FAIL</td>' in html


def test_report_of_an_empty_folder_says_everything_is_missing(tmp_path):
    md, _ = document.write_report(tmp_path)
    text = md.read_text()
    assert "None of the 24 published numbers of Tables 3 and 4 compared" in text
    assert "0 of 24" not in text and "0 run(s) found" in text
    assert "lateral force, steady and peak: no value (run `conventional_new_aar` not run)" in text
    assert "**0 of 18** ordering checks hold on our results (0 fail, 18 cannot be checked" in text
    assert "No curvature-study runs found" in text


def test_a_failed_main_run_is_named_with_its_error(fixture_dir):
    d = fixture_dir / "runs" / "forced_steered_heumann"
    s = json.loads((d / "summary.json").read_text())
    s.update(complete=False, error="CoSimulationError: WheelRail fmi2DoStep at t = 2.1 s")
    (d / "summary.json").write_text(json.dumps(s))
    (d / "run.json").write_text(json.dumps({"run_id": "forced_steered_heumann",
                                            "status": "failed", "error": s["error"]}))
    text = document.write_report(fixture_dir)[0].read_text()
    assert ("forced-steered, Heumann, contact work, steady and peak: no value (run "
            "`forced_steered_heumann` failed: CoSimulationError: WheelRail fmi2DoStep at "
            "t = 2.1 s)") in text
    # 22 of the fixture less its 4 numbers, out of the 20 that have a value
    assert ("**18 of 20** compared numbers of Tables 3 and 4 within 20% (4 of the 24 "
            "published numbers not compared: their runs are missing or failed)") in text


def test_a_spiral_150ft_run_replaces_the_main_run_in_the_spiral_study(fixture_dir):
    _run(fixture_dir, "spiral_150ft", fake_summary("spiral_150ft", force_lb=(4700, 5800),
                                                   radius_m=radius(10.0)))
    rows = report.spiral_rows(report.collect_runs(fixture_dir))
    assert [(ft, r.run_id) for ft, r in rows][1:4] == [
        (50.0, "spiral_50ft"), (100.0, "spiral_100ft"), (150.0, "spiral_150ft")]
    assert all(r.run_id != "conventional_new_aar" for _, r in rows)


def test_a_run_that_ended_unsettled_is_flagged(fixture_dir):
    d = fixture_dir / "runs" / "self_steered_new_aar"
    s = json.loads((d / "summary.json").read_text())
    s["leading_outer_wheel"].update(lateral_force_steady_drift=-0.034, work_steady_drift=0.004)
    (d / "summary.json").write_text(json.dumps(s))
    text = document.write_report(fixture_dir)[0].read_text()
    row = next(ln for ln in text.splitlines() if ln.startswith("| self_steered_new_aar |"))
    assert row.endswith("| not settled: steady values still drifting 3.4 % per 0.5 s |")
    assert row.startswith("| self_steered_new_aar | not settled |")
    settled = next(ln for ln in text.splitlines() if ln.startswith("| conventional_new_aar |"))
    assert "not settled" not in settled  # no drift keys (older summaries): not flagged


def test_study_tables_and_run_statistics_agree_on_an_unsettled_run(fixture_dir):
    """A run flagged not settled in the run statistics is not "ok" in its study's table
    (issue 25 item 11: curvature_2p5deg and spiral_25ft were "ok" there)."""
    for rid in ("curvature_2p5deg", "spiral_25ft"):
        d = fixture_dir / "runs" / rid
        s = json.loads((d / "summary.json").read_text())
        s["leading_outer_wheel"].update(lateral_force_steady_drift=0.015)
        (d / "summary.json").write_text(json.dumps(s))
    text = document.write_report(fixture_dir)[0].read_text()
    lines = [ln for ln in text.splitlines() if ln.startswith(("| curvature_2p5deg |",
                                                               "| spiral_25ft |"))]
    assert len(lines) == 4  # a study table row and a run-statistics row each
    for ln in lines:
        assert "| not settled |" in ln and "| ok |" not in ln, ln
    assert "| curvature_5deg |" in text  # the settled ones stay ok
    assert all("| ok |" in ln for ln in text.splitlines()
               if ln.startswith("| curvature_5deg |"))


def test_score_counts_only_the_numbers_compared():
    assert report.score_sentence(22, 24, 24) == (
        "22 of 24 published numbers of Tables 3 and 4 within 20%")
    assert report.score_sentence(3, 4, 24).startswith(
        "3 of 4 compared numbers of Tables 3 and 4 within 20% (20 of the 24 published")
    assert report.score_sentence(0, 0, 24).startswith("None of the 24 published numbers")


def test_report_only_on_a_folder_without_runs_is_a_user_mistake(tmp_path):
    from typer.testing import CliRunner

    from railcosim.orchestrator.cli import app

    res = CliRunner().invoke(app, ["reproduce", "--report-only", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert res.stderr.startswith(f"railcosim reproduce: --report-only: no results in {tmp_path}")
    assert not (tmp_path / "report.md").exists()


def test_report_only_on_a_partial_run_counts_what_was_compared(fixture_dir):
    """A partial --only run said "0 of 24" (issue 25 item 11)."""
    import shutil

    from typer.testing import CliRunner

    from railcosim.orchestrator.cli import app

    for d in (fixture_dir / "runs").iterdir():
        if d.name not in ("spiral_25ft", "conventional_new_aar"):
            shutil.rmtree(d)
    res = CliRunner().invoke(app, ["reproduce", "--report-only", "--out", str(fixture_dir)])
    assert res.exit_code == 0, res.output
    # conventional_new_aar: force and work, steady and peak; its force peak is +30 %
    assert res.stdout.splitlines()[0] == (
        "3 of 4 compared numbers of Tables 3 and 4 within 20% (20 of the 24 published "
        "numbers not compared: their runs are missing or failed)")
    shutil.rmtree(fixture_dir / "runs" / "conventional_new_aar")
    res = CliRunner().invoke(app, ["reproduce", "--report-only", "--out", str(fixture_dir)])
    assert res.stdout.startswith("None of the 24 published numbers of Tables 3 and 4 compared")
