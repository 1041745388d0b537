"""A vehicle variant swapped in by a scenario setting: the soft-primary-yaw parameter file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railcosim.fmus.vehicle.parameter_set import load_design, load_params
from railcosim.orchestrator.study.runner import build_system, run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
BASE = REPO / "scenarios/paper/conventional_new_aar.toml"
SOFT = REPO / "scenarios/variants/conventional_new_aar_soft_primary.toml"
T_END = 1.2  # into the entry spiral: the leading wheelset is near its flange


def test_the_variant_file_differs_from_table_1_only_in_k_px():
    soft = load_params(REPO / "scenarios/variants/params/conventional_new_aar_soft_primary.toml")
    base = load_design("conventional", "new_aar")
    assert soft.k_px == pytest.approx(base.k_px / 4, rel=1e-12)
    assert soft.with_values(k_px=base.k_px, source=base.source) == base


def test_the_scenario_hands_the_vehicle_fmu_the_file_beside_it():
    params = build_system(load_scenario(SOFT)).components["vehicle"].parameters
    assert Path(params["param_file"]).is_absolute()
    assert Path(params["param_file"]).is_file()


def _leading_aoa(path: Path, fmu_path) -> float:
    sc = load_scenario(path).with_updates(
        t_end_s=T_END, fmu_paths={"track": fmu_path("Track"), "wheelrail": fmu_path("WheelRail"),
                                  "vehicle": fmu_path("Vehicle")})
    res = run_scenario(sc)
    assert res.complete, res.error
    return float(np.max(np.abs(res.columns["vehicle.psi_ws[1]"])))


def test_softer_primary_yaw_gives_a_smaller_leading_angle_of_attack(fmu_path):
    stiff, soft = _leading_aoa(BASE, fmu_path), _leading_aoa(SOFT, fmu_path)
    # measured at 1.5 s: 1.02 mrad (Table 1) against 0.47 mrad (k_px / 4)
    assert soft < 0.8 * stiff
