"""One parameter contract: the scenario loader and each FMU's configure accept and refuse
the same values, in the same words (docs/model.md §1.1, docs/interfaces.md "Errors").

Both sides are driven from the FMU parameter tables: for every scenario key bound to an
FMU parameter, values at and around the row's bounds (and its choices) go once into a
scenario and once into the slave's ``configure`` (the FMU's own code, called directly).
A few bounds are also checked against the physics they come from, with values computed
here independently.
"""

from __future__ import annotations

import math
import re
import zipfile
from pathlib import Path
from typing import Any

import pytest

from railcosim.analysis.reference_solver import _cached_table
from railcosim.fmus.common.parameters import Bounds
from railcosim.fmus.common.profiles import PROFILES
from railcosim.fmus.common.slave_base import FmuInputError
from railcosim.fmus.track.slave import TrackSlave
from railcosim.fmus.vehicle.slave import VehicleSlave
from railcosim.fmus.wheelrail.slave import WheelRailSlave
from railcosim.orchestrator.errors import ScenarioError
from railcosim.orchestrator.study import parameter_binding as binding
from railcosim.orchestrator.study.scenario import scenario_from_dict
from railcosim.orchestrator.study.scenario_schema import SCHEMA

FT, IN = 0.3048, 0.0254
#: a wide curve (1 deg: R = 1746 m), so that the spirals' own bounds are reached first
BASE = {
    "track": {"degrees": "1 deg", "spiral": "150 ft"},
    "vehicle": {"speed": "45 ft/s", "truck": "conventional"},
    "contact": {"profile": "new_aar"},
    "run": {"t_end": "6 s"},
}
SLAVES = {"track": TrackSlave, "vehicle": VehicleSlave, "wheelrail": WheelRailSlave}


@pytest.fixture(autouse=True)
def _numpy_path(monkeypatch):
    monkeypatch.setenv("RAILCOSIM_JIT", "0")  # configure without compiling kernels


def scenario(**changes: dict[str, Any]) -> dict[str, Any]:
    data = {k: dict(v) for k, v in BASE.items()}
    for sec, kv in changes.items():
        data.setdefault(sec, {}).update(kv)
    if "radius" in data["track"]:
        del data["track"]["degrees"]
    return data


def scenario_problem(data: dict[str, Any]) -> str | None:
    try:
        scenario_from_dict(data)
    except ScenarioError as exc:
        return str(exc)
    return None


def configure_problem(role: str, changes: dict[str, Any]) -> str | None:
    """The FMU's configure on the base scenario's parameters with ``changes``."""
    values = binding.role_values(scenario_from_dict(scenario()))[role]
    values.update(changes)
    if role == "wheelrail" and values["profile_pair"] in PROFILES:
        values = _cached_table(values)  # a built-in table, computed once into build/cache
    slave = SLAVES[role](instance_name="contract")
    for name, value in values.items():
        slave.v[name][...] = value
    try:
        slave.configure()
    except FmuInputError as exc:
        return str(exc)
    return None


def written(key: str, value: Any) -> Any:
    """``value`` (SI) as the scenario file writes it."""
    spec = SCHEMA[key.split(".")[0]][key.split(".")[1]]
    return f"{value!r} {spec.unit}" if spec.kind == "quantity" else value


def probes(bounds: Bounds) -> list[float]:
    """Values at, just inside and just outside each end of ``bounds``."""
    out = []
    for end in (bounds.low, bounds.high):
        if end is not None:
            d = 1e-9 * max(abs(end), 1.0)
            out += [end - d, end, end + d]
    if bounds.high is None:
        out.append(1.0e3 * max(abs(bounds.low or 0.0), 1.0))
    return out


def _fmu_changes(key: str, value: Any) -> tuple[str, dict[str, Any]]:
    target = binding.SCENARIO_TARGETS[key][0]
    changes = {target.name: value}
    if target.name == "curve_degrees":
        changes["curve_radius"] = 0.0
    if target.name == "curve_radius":
        changes["curve_degrees"] = 0.0
    return target.role, changes


CASES = []
for _key in binding.SCENARIO_TARGETS:
    _row = binding.row(_key)
    _values = (list(_row.choices) + ["bogus"]) if _row.choices else probes(_row.bounds or Bounds())
    CASES += [(_key, v) for v in _values]


@pytest.mark.parametrize("key, value", CASES, ids=lambda x: str(x))
def test_scenario_and_fmu_accept_the_same_values(key, value):
    sec, name = key.split(".")
    in_scenario = scenario_problem(scenario(**{sec: {name: written(key, value)}})) is None
    in_fmu = configure_problem(*_fmu_changes(key, value)) is None
    assert in_scenario == in_fmu, (key, value, in_scenario, in_fmu)


@pytest.mark.parametrize("key", [k for k in binding.SCENARIO_TARGETS if binding.row(k).bounds])
def test_a_refused_value_is_refused_in_the_same_words(key):
    row = binding.row(key)
    bounds = row.bounds
    assert bounds is not None
    bad = (bounds.low - 1.0) if bounds.low is not None else bounds.high + 1.0
    sec, name = key.split(".")
    s_msg = scenario_problem(scenario(**{sec: {name: written(key, bad)}}))
    f_msg = configure_problem(*_fmu_changes(key, bad))
    allowed = f"allowed: {bounds.text(row.display_unit)}"
    assert s_msg is not None and f_msg is not None
    assert allowed in s_msg and allowed in f_msg, (s_msg, f_msg)
    assert f"{sec}.{name}" in s_msg and f"{row.name} = {bad!r}" in f_msg


def test_the_exported_systems_message_is_the_scenarios():
    """The case of docs/interfaces.md ("The whole system as one FMU")."""
    f_msg = configure_problem("track", {"spiral_length": -3.0})
    s_msg = scenario_problem(scenario(track={"spiral": "-3 m"}))
    assert f_msg == "spiral_length = -3.0 m; allowed: > 0 and <= 2000 m"
    assert 'track.spiral = "-3 m" (-3 m): out of range; allowed: > 0 and <= 2000 m' in s_msg


def test_the_defaults_are_the_same_on_both_sides():
    for key in binding.SCENARIO_TARGETS:
        spec = SCHEMA[key.split(".")[0]][key.split(".")[1]]
        if spec.default is not None:
            assert spec.default == binding.row(key).default, key
    # the paper scenarios' layout (docs/model.md §1.1): 100 ft tangent, 1500 ft curve
    sc = scenario_from_dict(scenario())
    assert sc.track.tangent_length_m == pytest.approx(100 * FT)
    assert sc.track.curve_length_m == pytest.approx(1500 * FT)
    assert sc.track.exit_spiral_length_m == pytest.approx(150 * FT)


# ------------------------------------------------ bounds against the physics (docs/model.md)
def _both(track: dict[str, Any], fmu: dict[str, Any]) -> tuple[bool, bool]:
    return (scenario_problem(scenario(track=track)) is None,
            configure_problem("track", fmu) is None)


@pytest.mark.parametrize("name, key", [("spiral_length", "spiral"),
                                       ("exit_spiral_length", "exit_spiral")])
def test_a_spiral_is_at_most_a_quarter_circle(name, key):
    # the faired spiral turns the heading by kappa_c L / 2 (T-4): L <= pi R
    r = 50 * FT / math.sin(math.radians(10.0) / 2)  # 10 deg, 100 ft chord (T-1)
    for factor, ok in ((1 - 1e-9, True), (1 + 1e-9, False)):
        length = math.pi * r * factor
        got = _both({"degrees": "10 deg", key: f"{length!r} m"},
                    {"curve_degrees": 10.0, "curve_radius": 0.0, name: length})
        assert got == (ok, ok), (factor, got)


def test_the_cant_angle_is_at_most_a_quarter_radian():
    # T-2: phi = asin(h / 2a) with 2a = 4.64 ft; the bound 0.25 rad
    h_max = 2 * 2.32 * FT * math.sin(0.25)
    for factor, ok in ((1 - 1e-9, True), (1 + 1e-9, False)):
        h = h_max * factor
        got = _both({"superelevation": f"{h!r} m"}, {"superelevation": h})
        assert got == (ok, ok), (factor, got)


def test_a_massless_rail_needs_damping_and_stiffness():
    # T-7: the rail's velocity is (F - k y) / c
    for fmu, track in (({"c_rail": 0.0}, {"rail_damping": "0 N*s/m"}),
                       ({"k_rail": 0.0}, {"rail_stiffness": "0 N/m"})):
        assert _both(track, fmu) == (False, False)
    assert _both({"rail_stiffness": "1.0e5 lbf/ft"},  # the paper's soft rail
                 {"k_rail": 1.0e5 * 4.4482216152605 / FT}) == (True, True)


def test_the_materials_and_friction_of_the_contact():
    # Poisson's ratio of a stable isotropic solid is at most 0.5; friction in (0, 1]
    assert configure_problem("wheelrail", {"poisson": 0.5}) is None
    assert "poisson = 0.5000000001; allowed: >= 0 and <= 0.5" in configure_problem(
        "wheelrail", {"poisson": 0.5000000001})
    assert configure_problem("wheelrail", {"mu": 1.0}) is None
    assert configure_problem("wheelrail", {"mu": 0.0}) is not None


# ------------------------------------------------ every FMU carries the contract it reads
@pytest.mark.parametrize("identifier, own", [
    ("Track", "track/parameters.py"), ("TrackIrregular", "track/parameters.py"),
    ("WheelRail", "wheelrail/parameters.py"),
    ("Vehicle", "vehicle/parameters.py")])
def test_each_fmu_packs_the_units_and_its_table(fmu_path, identifier, own):
    with zipfile.ZipFile(fmu_path(identifier)) as z:
        names = z.namelist()
        packed = [n for n in names if n.startswith("resources/") and n.endswith(".py")]
        for part in ("common/units.py", "common/parameters.py", "common/rails.py", own):
            assert any(n.endswith(part) for n in packed), (identifier, part)
        for n in packed:  # the bundled code imports nothing of the railcosim package
            assert not re.search(r"^\s*(from|import)\s+railcosim[.\s]", z.read(n).decode(),
                                 re.MULTILINE), n
    assert Path(fmu_path(identifier)).is_file()
