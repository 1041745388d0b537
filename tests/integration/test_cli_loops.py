"""A wiring that closes an algebraic loop: ``validate`` and ``run`` name its connections
before anything runs (model.md §4.1; fake FMUs)."""

from __future__ import annotations

from typer.testing import CliRunner

from railcosim.orchestrator.cli import app

runner = CliRunner()
LOOP = ("vehicle.Q_L -> wheelrail.Q_L", "vehicle.Q_R -> wheelrail.Q_R",
        "wheelrail.Fy_ws -> vehicle.Fy_ws")


def _looped(fake_scenario_file, fake_builds, fake_fmus):
    """The fake scenario with a vehicle whose wheel loads depend on the contact forces."""
    path = fake_scenario_file(t_end=0.05)
    text = path.read_text().replace(str(fake_fmus["vehicle"]),
                                    str(fake_builds["FakeLoopVehicle"]))
    path.write_text(text)
    return path


def test_validate_names_the_loop_of_a_scenario(fake_scenario_file, fake_builds, fake_fmus):
    looped = _looped(fake_scenario_file, fake_builds, fake_fmus)
    res = runner.invoke(app, ["validate", str(fake_fmus["track"]), "--scenario", str(looped)])
    assert res.exit_code == 1, res.output
    assert "1 algebraic loop(s) across FMU boundaries" in res.output
    for conn in LOOP:
        assert conn in res.output
    ok = runner.invoke(app, ["validate", str(fake_fmus["track"]), "--scenario",
                             str(fake_scenario_file(t_end=0.05, name="ok.toml"))])
    assert ok.exit_code == 0, ok.output
    assert "no algebraic loop" in ok.output


def test_run_refuses_the_loop_and_writes_nothing(fake_scenario_file, fake_builds, fake_fmus,
                                                 tmp_path):
    looped = _looped(fake_scenario_file, fake_builds, fake_fmus)
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(looped), "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert "algebraic loop" in res.output and "Traceback" not in res.output
    for conn in LOOP:
        assert conn in res.output
    assert not (out / "summary.json").exists()
