"""The engine registry (orchestrator/engines/registry.py) is the one list of engines:
the scenario schema, ``railcosim run --engine`` and its help, and ``run_scenario`` read it
(docs/orchestrator.md, "Engines"). No FMU is run here."""

from __future__ import annotations

import inspect
from dataclasses import replace
from pathlib import Path

import pytest
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app
from railcosim.orchestrator.engines import registry
from railcosim.orchestrator.engines.base import Engine
from railcosim.orchestrator.errors import RailcosimError, ScenarioError
from railcosim.orchestrator.study.runner import run_scenario
from railcosim.orchestrator.study.scenario import scenario_from_dict

BASE = {
    "track": {"degrees": "10 deg", "spiral": "150 ft"},
    "vehicle": {"speed": "45 ft/s", "truck": "conventional"},
    "contact": {"profile": "new_aar"},
    "run": {"t_end": "6 s"},
}
#: the engines the project documents (docs/orchestrator.md, "Engines")
DOCUMENTED = ("cosim", "reference", "libcosim")


def test_the_registry_holds_the_documented_engines_each_with_the_protocol():
    assert tuple(registry.ENGINES) == DOCUMENTED
    assert registry.DEFAULT_ENGINE in registry.ENGINES
    shape = inspect.signature(Engine.run)
    for name, entry in registry.ENGINES.items():
        assert entry.name == name and entry.description.strip()
        assert inspect.signature(type(entry.engine).run) == shape, name


def test_a_scenario_names_a_default_engine_and_a_bad_one_is_refused_with_the_names():
    sc = scenario_from_dict({**BASE, "run": {**BASE["run"], "engine": "reference"}})
    assert sc.default_engine == "reference"
    assert scenario_from_dict(BASE).default_engine == registry.DEFAULT_ENGINE
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict({**BASE, "run": {**BASE["run"], "engine": "refrence"}},
                           Path("curve.toml"))
    msg = str(info.value)
    assert 'curve.toml: run.engine = "refrence": allowed: ' + ", ".join(DOCUMENTED) in msg
    assert "did you mean 'reference'?" in msg


def test_run_help_lists_every_engine_of_the_registry():
    res = CliRunner().invoke(app, ["run", "-h"], terminal_width=400)
    assert res.exit_code == 0, res.output
    text = " ".join(res.output.split())
    for entry in registry.ENGINES.values():
        assert f"{entry.name}: {' '.join(entry.description.split())}" in text


def test_an_unknown_engine_is_refused_by_run_scenario_and_by_the_cli(tmp_path):
    with pytest.raises(RailcosimError, match="engine 'nope'; allowed: 'cosim', 'reference', "
                       "'libcosim'"):
        run_scenario(scenario_from_dict(BASE), engine="nope")
    res = CliRunner().invoke(app, ["run", "x.toml", "--out", str(tmp_path), "--engine", "nope"])
    assert res.exit_code == 2
    assert "'nope' is not one of 'cosim', 'reference', 'libcosim'" in res.output


def test_an_engine_whose_optional_package_is_missing_says_which_and_how(monkeypatch):
    entry = replace(registry.ENGINES["libcosim"], needs="no_such_package_railcosim")
    assert registry.unavailable(registry.ENGINES["cosim"]) is None
    assert registry.unavailable(entry) == (
        "engine 'libcosim' needs the optional package no_such_package_railcosim, which is not "
        "installed (pip install 'railcosim[libcosim]')")
    monkeypatch.setattr(registry, "ENGINES", {**registry.ENGINES, "libcosim": entry})
    with pytest.raises(RailcosimError, match="needs the optional package no_such_package"):
        run_scenario(scenario_from_dict(BASE), engine="libcosim")
