"""The report's wear section (orchestrator/report/wear_section.py): ranks and the panel."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from railcosim.orchestrator.report import paper_targets as pt
from railcosim.orchestrator.report.scoring import RunData
from railcosim.orchestrator.report.wear_section import ranking_table, ranks, wear_blocks


def test_ranks_smallest_first_ties_share():
    assert ranks([3.0, 1.0, None, 3.0, 2.0]) == [3, 1, None, 3, 2]


def _patch(rate_ug: float, rcf: float) -> dict:
    return {"t_gamma_steady_N": 0.0, "t_gamma_peak_N": 0.0,
           "wear_rate_steady_kg_per_m_m2": rate_ug * 1e-3,
           "wear_rate_peak_kg_per_m_m2": 2 * rate_ug * 1e-3,
           "mass_loss_steady_kg_per_m": 0.0, "mass_loss_peak_kg_per_m": 0.0,
           "rcf_damage_steady": rcf, "rcf_damage_peak": 2 * rcf}


def _summary(k: int, side: str = "R") -> dict:
    lead = {"wheelset": 1, "side": side, "tread": _patch(10.0 + k, 1e-5 * (6 - k)),
            "flange": _patch(0.0, 0.0)}
    return {"complete": True, "leading_outer_wheel": {"work_steady_J_per_m": 100.0 * k,
                                                      "work_peak_J_per_m": 110.0 * k},
            "wear": {"coefficient_set": "usfd_r8t", "material": "R8T", "source": "s",
                     "units": {}, "leading_outer_wheel": lead, "wheels": [lead] * 8}}


def _runs(base: Path) -> dict[str, RunData]:
    runs = {}
    for k, (truck, profile) in enumerate((t, p) for p in pt.PROFILES for t in pt.TRUCKS):
        rid = f"{truck}_{profile}"
        runs[rid] = RunData(rid, base / rid, _summary(k + 1), None)
    return runs


def test_ranking_table_ranks_ours_and_the_papers_work(tmp_path: Path):
    header, rows = ranking_table(_runs(tmp_path))
    assert header[:3] == ["case", "paper work steady [ft*lb/ft]", "work steady [J/m]"]
    assert len(rows) == 6 and rows[0][0] == "conventional, new AAR"
    # paper (Table 4, steady): conventional/new AAR 87 is the largest of the six
    assert rows[0][1] == "87 (6)"
    assert rows[0][2] == "100 (1)"
    col = header.index("tread wear steady [ug/(m.mm2)]")
    assert [r[col] for r in rows] == [f"{10 + k} ({k})" for k in range(1, 7)]
    col = header.index("tread RCF steady")
    assert rows[0][col] == "5.00e-05 (6)"
    assert rows[0][header.index("flange RCF peak")] == "0.00e+00 (1)"  # ties: all 1


def test_panel_per_run_from_the_wear_columns(tmp_path: Path):
    runs = _runs(tmp_path)
    d = runs["conventional_new_aar"].path
    d.mkdir(parents=True)
    t = np.linspace(0.0, 1.0, 11)
    pd.DataFrame({"t_s": t, "wear.rate_R1[1]": 0.01 + 0 * t, "wear.rate_R2[1]": 0 * t,
                  "wear.rcf_R1[1]": 1e-5 + 0 * t, "wear.rcf_R2[1]": 0 * t}
                 ).to_parquet(d / "timeseries.parquet")
    blocks = wear_blocks(tmp_path, runs)
    figs = [b for b in blocks if type(b).__name__ == "Figure"]
    assert len(figs) == 1 and (tmp_path / "figures" / "wear_conventional_new_aar.png").is_file()
    assert "publishes no wear or RCF numbers" in blocks[1].text


def test_values_equal_to_the_shown_digits_tie(tmp_path: Path):
    runs = _runs(tmp_path)
    for k, r in enumerate(runs.values()):  # 5.0004e-5 and 4.9996e-5 both show 5.00e-05
        r.summary["wear"]["leading_outer_wheel"]["tread"]["rcf_damage_peak"] = 5e-5 + 4e-9 * (
            -1) ** k
    header, rows = ranking_table(runs)
    col = header.index("tread RCF peak")
    assert {r[col] for r in rows} == {"5.00e-05 (1)"}


def test_a_panel_drawn_ahead_on_the_cluster_is_the_reports_own_and_is_not_redrawn(
        tmp_path: Path, monkeypatch):
    """draw_wear_panel (the batch's side job) writes the very file the report would draw;
    given as ``drawn``, the report uses it and draws nothing."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fakes"))
    from fake_runs import fake_summary, write_summary

    from railcosim.orchestrator.report import wear_section
    from railcosim.orchestrator.report.results import validate_summary
    from railcosim.orchestrator.report.scoring import collect_runs

    out = tmp_path / "rep"
    rid = "conventional_new_aar"
    d = out / "runs" / rid
    s = fake_summary(rid)
    s["wear"] = _summary(1)["wear"]
    assert validate_summary(s) == []
    write_summary(d, s)
    t = np.linspace(0.0, 1.0, 11)
    pd.DataFrame({"t_s": t, "wear.rate_R1[1]": 0.01 + t, "wear.rate_R2[1]": 0 * t,
                  "wear.rcf_R1[1]": 1e-5 * t, "wear.rcf_R2[1]": 0 * t}
                 ).to_parquet(d / "timeseries.parquet")
    ahead = wear_section.draw_wear_panel(out, rid)
    assert ahead == out / "figures" / f"wear_{rid}.png"
    drawn_bytes = ahead.read_bytes()
    ahead.unlink()
    wear_blocks(out, collect_runs(out))  # the report drawing it itself
    assert ahead.read_bytes() == drawn_bytes

    def no_drawing(*_a, **_k):
        raise AssertionError("the report drew a panel it was given")
    monkeypatch.setattr(wear_section, "wear_panel", no_drawing)
    blocks = wear_blocks(out, collect_runs(out), drawn=[ahead])
    assert [b.path for b in blocks if type(b).__name__ == "Figure"] == [
        Path("figures") / f"wear_{rid}.png"]
    # a panel said to be drawn but absent is drawn again (here: refused by the patch)
    ahead.unlink()
    try:
        wear_blocks(out, collect_runs(out), drawn=[ahead])
    except AssertionError as exc:
        assert "drew a panel" in str(exc)
    else:
        raise AssertionError("a missing panel was not redrawn")


def test_no_panel_ahead_for_a_run_without_a_valid_summary(tmp_path: Path):
    from railcosim.orchestrator.report.wear_section import draw_wear_panel

    (tmp_path / "runs" / "conventional_new_aar").mkdir(parents=True)
    assert draw_wear_panel(tmp_path, "conventional_new_aar") is None
    assert not (tmp_path / "figures").exists()
