"""SSP 1.0 export of a scenario's system: schema-valid, parsed by fmpy, runs identically."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app
from railcosim.orchestrator.exchange.ssp import SspError, export_ssp, validate_ssp
from railcosim.orchestrator.exchange.ssp_load import load_ssp
from railcosim.orchestrator.exchange.ssp_run import load_ssp_run
from railcosim.orchestrator.study.runner import build_system, run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios/paper/conventional_new_aar.toml"
T_END = 0.1
OVERRIDES = {"run.t_end": '"0.1 s"', "output.decimation": "2"}


@pytest.fixture(scope="module")
def scenario(fmu_path):
    sc = load_scenario(SCENARIO, OVERRIDES)
    return sc.with_updates(fmu_paths={"track": fmu_path("Track"),
                                      "wheelrail": fmu_path("WheelRail"),
                                      "vehicle": fmu_path("Vehicle")})


@pytest.fixture(scope="module")
def ssp(scenario, tmp_path_factory) -> Path:
    return export_ssp(scenario, build_system(scenario),
                      tmp_path_factory.mktemp("ssp") / "demo.ssp", overrides=OVERRIDES)


def test_package_is_valid_ssp_1_0_and_fmpy_reads_it(ssp, scenario):
    assert validate_ssp(ssp) == []
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp), validate=True)  # fmpy validates SSD and SSVs itself
    comps = {c.name: c for c in ssd.system.elements}
    assert set(comps) == {"vehicle", "track", "wheelrail"}
    with zipfile.ZipFile(ssp) as zf:
        for c in comps.values():
            assert c.source in zf.namelist()
    system = build_system(scenario)
    for role, comp in system.components.items():
        (binding,) = comps[role].parameterBindings
        names = {p.name for p in binding.parameterValues[0].parameters}
        assert names == set(comp.parameters)
    s_station = [c for c in ssd.system.connections
                 if c.startElement == "vehicle" and c.endElement == "track"]
    assert [c.endConnector for c in s_station] == [f"s_station[{i}]" for i in range(1, 8)]
    assert ssd.system.connections and len(ssd.units) > 5


def test_libcosim_loads_the_package(ssp):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=500_000)
    assert sorted(s.name.decode() for s in ex.slave_infos()) == ["track", "vehicle",
                                                                 "wheelrail"]


def test_round_trip_runs_with_the_same_results(ssp, scenario, tmp_path):
    sc2, system = load_ssp_run(ssp, {}, tmp_path)
    assert sc2.t_end_s == pytest.approx(T_END) and sc2.decimation == 2
    direct = run_scenario(scenario)
    via_ssp = run_scenario(sc2, system=system)
    assert direct.complete and via_ssp.complete
    assert direct.columns.keys() == via_ssp.columns.keys()
    for k in direct.columns:
        np.testing.assert_array_equal(direct.columns[k], via_ssp.columns[k], err_msg=k)


def test_cli_runs_an_ssp(ssp, tmp_path):
    res = CliRunner().invoke(app, ["run", str(ssp), "--out", str(tmp_path / "out"), "-q",
                                   "--no-plots"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "out" / "summary.json").is_file()
    res = CliRunner().invoke(app, ["run", str(ssp), "--out", str(tmp_path / "o2"),
                                   "--set", 'vehicle.speed="40 ft/s"'])
    assert res.exit_code == 2
    assert "the SSP's parameter sets fix the model" in res.output


def _edit(src: Path, dst: Path, drop: str | None = None,
          edits: dict[str, tuple[str, str]] | None = None) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for name in zin.namelist():
            if name == drop:
                continue
            data = zin.read(name)
            if edits and name in edits:
                old, new = edits[name]
                text = data.decode()
                assert old in text, (name, old)
                data = text.replace(old, new, 1).encode()
            zout.writestr(name, data)
    return dst


@pytest.mark.parametrize(("kind", "drop", "edits", "message"), [
    ("missing FMU", "resources/Vehicle.fmu", None,
     r"component 'vehicle': FMU 'resources/Vehicle.fmu' is not in the package"),
    ("dangling connection", None,
     {"SystemStructure.ssd": ('endConnector="s_station[1]"', 'endConnector="s_stationX[1]"')},
     r"connection vehicle.s_station\[1\] -> track.s_stationX\[1\]: component 'track' has no "
     r"connector 's_stationX\[1\]'"),
    ("unit mismatch", None,
     {"SystemStructure.ssd": ('startConnector="s_station[1]"', 'startConnector="V"')},
     r"connection vehicle.V -> track.s_station\[1\]: unit mismatch, 'm/s' -> 'm'"),
    ("unknown parameter", None,
     {"resources/track.ssv": ('name="k_rail"', 'name="k_rail_typo"')},
     r"component 'track' \(resources/track.ssv\): parameter 'k_rail_typo' is not a parameter "
     r"of Track.fmu; parameters: .*k_rail"),
    ("parameter unit", None,
     {"resources/track.ssv": ('unit="N/m"', 'unit="N.s/m"')},
     r"parameter 'k_rail' in 'N.s/m'; the FMU variable's unit is 'N/m'"),
])
def test_bad_packages_give_clear_errors(ssp, tmp_path, kind, drop, edits, message):
    bad = _edit(ssp, tmp_path / "bad.ssp", drop, edits)
    with pytest.raises(SspError, match=message):
        load_ssp(bad, tmp_path / "work")
    res = CliRunner().invoke(app, ["run", str(bad), "--out", str(tmp_path / "out"), "-q"])
    assert res.exit_code == 2, (kind, res.output)


def test_a_missing_fmu_is_one_problem_not_one_per_connection(ssp, tmp_path):
    """Issue 25 item 10: dropping Vehicle.fmu gave 109 problems (each of its connections
    again); the cause is named once."""
    bad = _edit(ssp, tmp_path / "no_vehicle.ssp", "resources/Vehicle.fmu")
    with pytest.raises(SspError) as err:
        load_ssp(bad, tmp_path / "work")
    assert str(err.value).startswith("no_vehicle.ssp: 1 problem(s):\n  - component 'vehicle': "
                                     "FMU 'resources/Vehicle.fmu' is not in the package")
    assert "connection" not in str(err.value)


def test_a_missing_package_is_no_such_file(tmp_path):
    res = CliRunner().invoke(app, ["run", str(tmp_path / "gone.ssp"), "--out",
                                   str(tmp_path / "out")])
    assert res.exit_code == 2
    assert res.stderr == f"railcosim run: {tmp_path / 'gone.ssp'}: no such file\n"
