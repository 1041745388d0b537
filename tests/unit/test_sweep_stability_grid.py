"""Stability sweep definitions, summaries and the printed table (no Dask, no linearisation)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from railcosim.analysis.stability import LinearModel, Mode, SpeedScan
from railcosim.orchestrator.errors import SweepError
from railcosim.orchestrator.report.results import KIND_SCHEMAS, load_schema, validate_summary
from railcosim.orchestrator.study.scenario import load_scenario
from railcosim.orchestrator.study.stability_run import StabilityRun
from railcosim.orchestrator.study.sweep_grid import build_grid, run_id
from railcosim.orchestrator.study.sweep_stability import (
    POINTS,
    SPEED_KEY,
    build_stability_grid,
    make_study,
    point_summary,
    table_lines,
)
from railcosim.orchestrator.study.vehicle_overrides import VEHICLE_OVERRIDES_KEY, vehicle_override

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "scenarios" / "paper" / "conventional_new_aar.toml"
FT_S = 0.3048


def test_grid_speeds_vehicle_keys_and_scenario_keys(fmu_dir, tmp_path):
    study = make_study("80..100 mph", 3, fmu_dir=fmu_dir)
    tasks = build_stability_grid(DEMO, ["k_px=1e5 lb/ft", "speed=150ft/s,450ft/s",
                                        "profile=new_aar,heumann"], tmp_path, None, study)
    assert len(tasks) == 4
    first = tasks[0]
    params = dict(first.params)
    assert list(params) == ["vehicle.k_px", SPEED_KEY, "contact.profile"]  # --vary order
    assert first.run_id == run_id(params)
    assert Path(first.out_dir) == tmp_path.resolve() / POINTS / first.run_id
    # 450 ft/s = 137 m/s: above a run's 100 m/s, allowed for a linear analysis
    speeds = sorted(float(dict(t.run_args)["speed_m_s"]) for t in tasks)
    assert speeds == pytest.approx([150 * FT_S] * 2 + [450 * FT_S] * 2, rel=1e-15)
    overrides = dict(first.overrides)
    assert json.loads(overrides[VEHICLE_OVERRIDES_KEY]) == "k_px = 1e5 lb/ft"
    assert load_scenario(DEMO, overrides).fmu_parameters["vehicle"]["overrides"] == \
        "k_px = 1e5 lb/ft"
    assert {dict(t.overrides)["contact.profile"] for t in tasks} == {"new_aar", "heumann"}
    # resume keys: not a run sweep's, and they change with the study
    run_digest = build_grid(DEMO, ["profile=new_aar"], tmp_path)[0].inputs_digest
    assert run_digest not in {t.inputs_digest for t in tasks}
    other = build_stability_grid(DEMO, ["k_px=1e5 lb/ft", "speed=150ft/s,450ft/s",
                                        "profile=new_aar,heumann"], tmp_path, None,
                                 make_study("80..100 mph", 3, saturated=True, fmu_dir=fmu_dir))
    assert [t.run_id for t in other] == [t.run_id for t in tasks]
    assert not {t.inputs_digest for t in other} & {t.inputs_digest for t in tasks}


def test_vehicle_values_go_after_the_scenario_own_overrides(fmu_dir, tmp_path):
    sets = {VEHICLE_OVERRIDES_KEY: '"k_py = 7e5 lb/ft; k_px = 1e5 lb/ft"'}
    tasks = build_stability_grid(DEMO, ["vehicle.k_px=2e5lb/ft"], tmp_path, sets,
                                 make_study(fmu_dir=fmu_dir))
    text = json.loads(dict(tasks[0].overrides)[VEHICLE_OVERRIDES_KEY])
    assert text == "k_py = 7e5 lb/ft; k_px = 1e5 lb/ft; k_px = 2e5 lb/ft"
    assert tasks[0].run_args == ()  # no speed varied: the range is scanned
    assert vehicle_override("T_o", "0") == "T_o = 0"
    assert vehicle_override("k_b2", "1.5e3ft*lb/rad") == "k_b2 = 1.5e3 ft*lb/rad"


def test_every_problem_is_listed_together(fmu_dir, tmp_path):
    with pytest.raises(SweepError) as e:
        build_stability_grid(DEMO, ["speed=-1m/s", "spiral=25ft", "vehicle.c_xx=1N*s/m",
                                    "track.spirl=25ft"], tmp_path, None,
                             make_study(fmu_dir=fmu_dir))
    msg = str(e.value)
    assert msg.startswith("3 problem(s) in the stability sweep (nothing was run)")
    assert "speed '-1m/s' (-1 m/s): allowed > 0 m/s" in msg
    assert "track.spiral cannot change a stability point" in msg
    assert "unknown key 'vehicle.c_xx'" in msg
    assert "did you mean 'track.spiral'" in msg  # from the run sweep's key check
    with pytest.raises(SweepError, match="at least one --vary"):
        build_stability_grid(DEMO, [], tmp_path, None, make_study(fmu_dir=fmu_dir))


def _mode(lam: complex) -> Mode:
    return Mode(lam, {"wheelset 1": 0.6, "truck 1": 0.4})


def _run(speeds, scans) -> StabilityRun:
    return StabilityRun(scenario="demo", speeds=np.asarray(speeds), scans=scans,
                        wall_time_s=1.25, overrides={}, linear_creep=True)


def _lm(V, lam):
    return LinearModel(V=V, A=np.zeros((1, 1)), x_eq=np.zeros(1), residual=0.0,
                       modes=[_mode(lam)])


def test_point_summary_at_a_speed_is_the_eigenvalue_and_valid():
    lam = {"damper_in_band": complex(-0.5, 2 * math.pi * 0.6),
           "damper_removed": complex(0.25, 2 * math.pi * 3.0)}
    scans = {r: SpeedScan(r, [42.0], [_lm(42.0, lam[r])]) for r in lam}
    s = point_summary(_run([42.0], scans), load_scenario(DEMO), 42.0)
    assert validate_summary(s) == []
    jsonschema.validate(s, load_schema(KIND_SCHEMAS["stability"]))
    band, removed = s["damper_in_band"], s["damper_removed"]
    assert band["least_damped_frequency_Hz"] == pytest.approx(0.6, rel=1e-12)
    assert band["least_damped_damping_ratio"] == pytest.approx(0.5 / abs(lam["damper_in_band"]))
    assert band["stable"] is True and removed["stable"] is False
    assert removed["least_damped_re_1_per_s"] == 0.25
    assert removed["least_damped_mode"] == "wheelset 1 60% + truck 1 40%"
    assert removed["critical_speed_m_s"] is None and s["n_speeds"] == 1
    assert s["track"] == "tangent" and s["speed_m_s"] == 42.0


def test_point_summary_over_a_range_gives_the_critical_speed():
    grid = [10.0, 50.0]
    crossing = SpeedScan("damper_removed", grid, [_lm(v, -1 + 0j) for v in grid],
                         critical_speed=41.78, critical_mode=_mode(complex(0, 2 * math.pi * 2.8)))
    stable = SpeedScan("damper_in_band", grid, [_lm(v, -1 + 0j) for v in grid])
    s = point_summary(_run(grid, {"damper_in_band": stable, "damper_removed": crossing}),
                      load_scenario(DEMO), None)
    assert validate_summary(s) == []
    assert s["damper_removed"]["critical_speed_m_s"] == 41.78
    assert s["damper_removed"]["critical_frequency_Hz"] == pytest.approx(2.8, rel=1e-12)
    assert s["damper_removed"]["stable"] is False
    assert s["damper_in_band"]["stable"] is True
    assert s["damper_in_band"]["least_damped_re_1_per_s"] is None
    assert (s["speed_low_m_s"], s["speed_high_m_s"], s["n_speeds"]) == (10.0, 50.0, 2)


def test_kinds_do_not_validate_as_each_other():
    lam = complex(-0.5, 1.0)
    scans = {r: SpeedScan(r, [42.0], [_lm(42.0, lam)])
             for r in ("damper_in_band", "damper_removed")}
    s = point_summary(_run([42.0], scans), load_scenario(DEMO), 42.0)
    broken = {k: v for k, v in s.items() if k != "damper_removed"}
    assert "$: missing key 'damper_removed'" in validate_summary(broken)
    assert any("unexpected key 'kind'" in p
               for p in validate_summary({**s, "kind": "run-summary"}))


def test_table_lines(tmp_path):
    lam = complex(0.25, 2 * math.pi * 3.0)
    scans = {r: SpeedScan(r, [42.0], [_lm(42.0, lam)])
             for r in ("damper_in_band", "damper_removed")}
    point = tmp_path / "p1"
    point.mkdir()
    (point / "summary.json").write_text(json.dumps(
        point_summary(_run([42.0], scans), load_scenario(DEMO), 42.0)))
    records = [{"run_id": "p1", "params": {SPEED_KEY: "42m/s"}, "status": "ok",
                "out_dir": str(point)},
               {"run_id": "p2", "params": {SPEED_KEY: "43m/s"}, "status": "failed",
                "error": "StabilityError: boom\nmore", "out_dir": str(tmp_path / "none")}]
    lines = table_lines(records)
    assert lines[0].split()[:4] == ["vehicle.speed", "in", "band:", "Re"]
    assert lines[1].split() == ["42m/s", "+0.2500", "3.000", "-0.0133", "no",
                                "+0.2500", "3.000", "-0.0133", "no"]
    assert lines[2].split() == ["43m/s", "failed:", "StabilityError:", "boom"]
