"""examples/minimal_track: a Track FMU written directly with pythonfmu passes the role check."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from railcosim.orchestrator.cosim.fmu_instance import rows_of
from railcosim.orchestrator.cosim.interface_check import (
    check_interface,
    interface_problems,
    role_interface,
)
from railcosim.orchestrator.cosim.master import Master
from railcosim.orchestrator.cosim.system import default_system
from railcosim.orchestrator.errors import InterfaceError
from railcosim.orchestrator.study.runner import build_system
from railcosim.orchestrator.study.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
BUILD = REPO / "examples/minimal_track/build.py"


def _builder():
    spec = importlib.util.spec_from_file_location("minimal_track_build", BUILD)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def minimal(tmp_path_factory) -> Path:
    return _builder().build(tmp_path_factory.mktemp("minimal_track"))


def test_minimal_track_passes_the_track_interface_check(minimal):
    rows = rows_of(read_model_description(str(minimal)))
    check_interface("track", str(minimal), rows, role_interface("track"))  # no error


def test_without_units_it_is_rejected_naming_each_variable(tmp_path):
    fmu = _builder().build(tmp_path, units=False)
    rows = rows_of(read_model_description(str(fmu)))
    problems = interface_problems("track", str(fmu), rows, role_interface("track"))
    assert f"track ({fmu}): variable 's_station': unit None, required 'm'" in problems
    assert len(problems) == len(role_interface("track"))  # every Real row lacks its unit
    with pytest.raises(InterfaceError, match=r"does not provide the track interface "
                       r"\(9 problem\(s\)\)"):
        check_interface("track", str(fmu), rows, role_interface("track"))


def test_in_the_wrong_role_the_missing_rows_are_named(minimal):
    rows = rows_of(read_model_description(str(minimal)))
    with pytest.raises(InterfaceError, match=r"variable 'Fy_ws' missing; required: output Real "
                       r"\[N\] of size >= 4 \(-> vehicle.Fy_ws\)"):
        check_interface("wheelrail", str(minimal), rows, role_interface("wheelrail"))


def test_the_master_runs_it_with_the_project_vehicle_and_contact(minimal, fmu_path):
    """On the straight track nothing moves laterally; the rails (WheelRail's) only spread
    symmetrically under the tread's normal-force components."""
    sc = load_scenario(REPO / "scenarios/paper/conventional_new_aar.toml")
    base = build_system(sc.with_updates(fmu_paths={"wheelrail": fmu_path("WheelRail"),
                                                   "vehicle": fmu_path("Vehicle")}))
    params = {r: dict(c.parameters) for r, c in base.components.items()}
    params["track"] = {"k_rail": sc.track.rail_stiffness_N_per_m,
                       "c_rail": sc.track.rail_damping_Ns_per_m}
    system = default_system(parameters=params, paths={
        "track": minimal, "wheelrail": fmu_path("WheelRail"), "vehicle": fmu_path("Vehicle")})
    with Master(system) as m:
        m.setup()
        m.run(0.2)
        y = np.asarray(m.value("vehicle", "y_ws"))
        assert m.stats.accepted > 0 and m.stats.mode_changes == []
        assert np.all(np.abs(y) < 1e-6)
        wr = m.instances["wheelrail"]
        y_l, y_r = np.asarray(wr.get("y_rail_L")), np.asarray(wr.get("y_rail_R"))
        np.testing.assert_allclose(y_l, -y_r, rtol=1e-6, atol=1e-12)
        assert np.all(np.abs(y_r) < 1e-4)
