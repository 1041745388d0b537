"""Summary figures, the summary schema, atomic writing."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from railcosim.orchestrator.cosim.statistics import ModeChange, Statistics
from railcosim.orchestrator.report.columns import outer_side
from railcosim.orchestrator.report.files import atomic_write
from railcosim.orchestrator.report.results import (
    Result,
    load_schema,
    peak_abs,
    steady_mean,
    summarize,
    two_point_intervals,
    validate_summary,
    write_results,
)
from railcosim.orchestrator.study.scenario import scenario_from_dict


def scenario(hand="left"):
    return scenario_from_dict({
        "track": {"degrees": "10 deg", "hand": hand},
        "vehicle": {"speed": "45 ft/s", "truck": "conventional"},
        "contact": {"profile": "new_aar"}, "run": {"t_end": "2 s"}})


def synthetic(hand="left", n=2001):
    t = np.linspace(0.0, 2.0, n)
    cols = {"t_s": t, "h_s": np.full(n, 1e-3)}
    for i in range(1, 5):
        cols[f"vehicle.y_ws[{i}]"] = -0.005 * np.minimum(t, 1.0) * i
        cols[f"vehicle.psi_ws[{i}]"] = 0.002 * np.sin(np.pi * t) + 0.001
        cols[f"wheelrail.mode[{i}]"] = np.where(t > 0.5, 2, 0).astype(np.int64)
        for s in ("L", "R"):
            cols[f"wheelrail.F_rail_{s}[{i}]"] = np.zeros(n)
            cols[f"wheelrail.W_{s}[{i}]"] = np.full(n, 10.0 + 1.0 * i)  # tread + flange
    # leading outer wheel of a left-hand curve = wheelset 1 right wheel, pushing -y
    f = -2.0e4 * np.minimum(t, 1.0) - 3.0e3 * np.exp(-((t - 1.0) / 0.05) ** 2)
    cols["wheelrail.F_rail_R[1]" if hand == "left" else "wheelrail.F_rail_L[1]"] = (
        f if hand == "left" else -f)
    stats = Statistics(accepted=2000, rejected=3, min_step_s=1e-5, max_step_s=7.5e-4,
                       t_reached_s=2.0, wall_time_s=1.0)
    stats.mode_changes = [ModeChange(0.5 + 0.01 * i, 0.5, i + 1, 0, 2) for i in range(4)]
    return Result(scenario(hand), cols, stats)


def test_outer_side():
    assert outer_side("left") == "R" and outer_side("right") == "L"


def test_steady_mean_is_time_weighted_over_the_last_half_second():
    t = np.array([0.0, 1.0, 1.5, 1.6, 2.0])
    y = np.array([9.0, 9.0, 1.0, 1.0, 1.0])
    assert steady_mean(t, y) == pytest.approx(1.0)
    t = np.linspace(0, 2, 401)
    assert steady_mean(t, t) == pytest.approx(1.75)


def test_peak_abs():
    t = np.array([0.0, 1.0, 2.0])
    assert peak_abs(t, np.array([1.0, -5.0, 3.0])) == (5.0, 1.0)


def test_two_point_intervals():
    mc = [ModeChange(1.0, 0.99, 1, 0, 2), ModeChange(2.0, 1.99, 1, 2, 0),
          ModeChange(3.0, 2.99, 1, 0, 1), ModeChange(1.5, 1.49, 3, 0, 2)]
    iv = two_point_intervals(mc, [0, 2, 0, 0], 0.0, 4.0)
    assert iv == [[[1.0, 2.0], [3.0, 4.0]], [[0.0, 4.0]], [[1.5, 4.0]], []]


@pytest.mark.parametrize("hand", ["left", "right"])
def test_summary_figures(hand):
    s = summarize(synthetic(hand))
    lo = s["leading_outer_wheel"]
    assert lo["lateral_force_steady_N"] == pytest.approx(2.0e4, rel=1e-6)  # outward positive
    assert lo["lateral_force_peak_N"] == pytest.approx(2.3e4, rel=1e-3)
    assert lo["lateral_force_peak_time_s"] == pytest.approx(1.0, abs=1e-3)
    outer = 1.0  # wheelset 1 flange work
    assert lo["work_steady_J_per_m"] == pytest.approx(10.0 + outer)
    assert s["front_truck_work_steady_J_per_m"] == pytest.approx(4 * 10 + 2 * (1 + 2))
    assert s["vehicle_work_peak_J_per_m"] == pytest.approx(8 * 10 + 2 * (1 + 2 + 3 + 4))
    ws = s["wheelsets"]
    assert [w["first_two_point_time_s"] for w in ws] == pytest.approx([0.5, 0.51, 0.52, 0.53])
    assert ws[1]["max_abs_lateral_m"] == pytest.approx(0.01)
    assert ws[1]["steady_lateral_m"] == pytest.approx(-0.01)
    assert ws[0]["max_abs_aoa_rad"] == pytest.approx(0.003, rel=1e-4)
    assert s["steps"] == {"accepted": 2000, "rejected": 3, "mode_changes": 4,
                          "min_step_s": 1e-5, "max_step_s": 7.5e-4}
    assert s["real_time_factor"] == pytest.approx(2.0)
    assert validate_summary(s) == []


def test_summary_keys_are_exactly_the_schemas():
    s = summarize(synthetic())
    schema = load_schema()
    assert set(s) == set(schema["required"]) == set(schema["properties"])


def test_validator_finds_problems():
    s = summarize(synthetic())
    s["extra"] = 1
    del s["truck"]
    s["wheelsets"] = s["wheelsets"][:3]
    s["steps"]["accepted"] = 1.5
    probs = validate_summary(s)
    assert "$: missing key 'truck'" in probs
    assert "$: unexpected key 'extra'" in probs
    assert "$.wheelsets: 3 items, at least 4" in probs
    assert any("$.steps.accepted" in p for p in probs)


def test_validator_agrees_with_jsonschema():
    jsonschema = pytest.importorskip("jsonschema")
    s = summarize(synthetic())
    jsonschema.validate(s, load_schema())


def test_empty_run_still_gives_a_valid_incomplete_summary():
    r = Result(scenario(), {"t_s": np.zeros(0)}, Statistics(), complete=False, error="boom")
    s = summarize(r)
    assert s["complete"] is False and s["error"] == "boom"
    assert s["leading_outer_wheel"]["lateral_force_peak_N"] is None
    assert validate_summary(s) == []


def test_atomic_write_leaves_nothing_on_failure(tmp_path: Path):
    target = tmp_path / "summary.json"
    target.write_text("old")

    def broken(tmp: Path) -> None:
        tmp.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(target, broken)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_write_results(tmp_path: Path):
    r = synthetic()
    paths = write_results(r, tmp_path, plots=False)
    assert paths[-1].name == "summary.json"  # written last
    s = json.loads((tmp_path / "summary.json").read_text())
    assert validate_summary(s) == []
    ev = json.loads((tmp_path / "events.json").read_text())
    assert len(ev["mode_changes"]) == 4


def test_lateral_force_prefers_the_wheel_force_row():
    from railcosim.orchestrator.report.columns import lateral_force_column

    cols = {"wheelrail.Y_R[1]": 0, "wheelrail.F_rail_R[1]": 0, "wheelrail.F_rail_L[1]": 0}
    assert lateral_force_column(cols, "R") == ("wheelrail.Y_R[1]", 1.0)  # toward centre
    assert lateral_force_column(cols, "L") == ("wheelrail.F_rail_L[1]", 1.0)  # +y = outward
    assert lateral_force_column({"wheelrail.F_rail_R[1]": 0}, "R") == (
        "wheelrail.F_rail_R[1]", -1.0)
    assert lateral_force_column({}, "R") == (None, 1.0)


def test_steady_drift_of_an_exponential_settling():
    """y = c + a exp(-t/tau): the two window means in closed form."""
    from railcosim.orchestrator.report.results import steady_drift

    c, a, tau, w = 10.0, 2.0, 1.5, 0.5
    t = np.linspace(0.0, 6.0, 60001)
    y = c + a * np.exp(-t / tau)

    def mean(t0, t1):
        return c + a * tau * (np.exp(-t0 / tau) - np.exp(-t1 / tau)) / (t1 - t0)

    last, prev = mean(6.0 - w, 6.0), mean(6.0 - 2 * w, 6.0 - w)
    assert steady_drift(t, y) == pytest.approx((last - prev) / last, rel=1e-6)
    assert steady_drift(t, np.full_like(t, 3.0)) == 0.0
    assert steady_drift(t[t < 0.9], y[t < 0.9]) is None  # shorter than two windows
