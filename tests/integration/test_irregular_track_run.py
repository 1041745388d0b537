"""Curve entry on the irregular track FMU swapped in by a scenario setting (issue 7)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railcosim.orchestrator.study.runner import build_system, run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

SCENARIO = (Path(__file__).resolve().parents[2] / "scenarios" / "variants"
            / "conventional_new_aar_irregular.toml")


def test_curve_entry_on_irregular_track_completes_and_feeds_the_contact(fmu_path):
    fmu_path("TrackIrregular")  # built (fresh if the sources changed)
    sc = load_scenario(SCENARIO, {"run.t_end": "1.2 s"})
    assert sc.fmu_paths["track"].name == "TrackIrregular.fmu"
    res = run_scenario(sc)
    assert res.complete, res.error
    # the rails carry the irregularity: WheelRail's rail position is its elastic
    # displacement plus the track's unstrained position (T-14)
    y_rail = np.asarray(res.columns["wheelrail.y_rail_R[1]"])
    y_irr = np.asarray(res.columns["track.y_irr_R[1]"])
    assert np.max(np.abs(y_irr)) > 1e-4
    assert 0.0 < np.max(np.abs(y_rail - y_irr)) < 1e-3  # the elastic part: loaded rails
    names = {c.input for c in build_system(sc).connections}
    assert {"y_irr_L", "y_irr_R", "v_irr_L", "v_irr_R"} <= names
