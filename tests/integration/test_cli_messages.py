"""Messages that name the real mistake, and the demo's and track-demo's output
(issue 25 items 9, 10, 12; fake FMUs except track-demo's real Track.fmu)."""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

from typer.testing import CliRunner

from railcosim.orchestrator.cli import app

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
runner = CliRunner()


def fake_sets(fake_fmus: dict[str, Path]) -> list[str]:
    return [a for role, path in fake_fmus.items() for a in ("--set", f'fmu.{role}.path="{path}"')]


def test_set_without_a_section_names_the_key_it_meant(tmp_path):
    res = runner.invoke(app, ["run", str(PAPER / "spiral_25ft.toml"), "--set", "spiral=50ft",
                              "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert res.stderr == ("railcosim run: --set spiral=50ft: --set needs section.key (the TOML "
                          "table and its key); did you mean --set track.spiral=50ft?\n")
    assert "unknown key" not in res.output and "spiral_25ft.toml" not in res.output


def test_set_step_policy_switches_the_policy(fake_fmus, tmp_path):
    """The file's tread_step/flange_step belong to its 'paper' policy: a --set policy
    replaces them (docs/orchestrator.md); a --set key the new policy does not read is
    still refused, and named as the --set."""
    out = tmp_path / "o"
    args = ["run", str(PAPER / "spiral_25ft.toml"), "--set", "step.policy=fixed", "--set",
            "step.step='1 ms'", "--set", "run.t_end='0.02 s'", "--no-plots", "-q", "--out",
            str(out), *fake_sets(fake_fmus)]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    steps = json.loads((out / "summary.json").read_text())["steps"]
    assert steps["accepted"] == 20 and steps["min_step_s"] == steps["max_step_s"] == 1e-3
    res = runner.invoke(app, [*args, "--set", "step.tread_step='1 ms'"])
    assert res.exit_code == 2
    assert "--set step.tread_step is not used by policy 'fixed' (its keys: step)" in res.output


def test_a_folder_an_fmu_and_a_zip_are_named_for_what_they_are(tmp_path):
    fmu = tmp_path / "system.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
    cases = {
        str(PAPER): f"{PAPER}: is a folder, not a scenario file; give one of its ",
        str(fmu): f"{fmu}: is an FMU, not a scenario file",
    }
    for path, start in cases.items():
        res = runner.invoke(app, ["run", path, "--out", str(tmp_path / "o")])
        assert res.exit_code == 2, res.output
        assert res.stderr.startswith(f"railcosim run: {start}"), res.stderr
    res = runner.invoke(app, ["stability", str(fmu), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "is an FMU, not a scenario file" in res.stderr


def test_demo_prints_its_summary_once(fake_fmus, tmp_path):
    out = tmp_path / "demo"
    res = runner.invoke(app, ["demo", "--out", str(out), "--set", 'run.t_end="0.1 s"',
                              *fake_sets(fake_fmus)])
    assert res.exit_code == 0, res.output
    assert res.output.count("steps") == 1  # the table's caption, not a second summary line
    assert "leading outer wheel: lateral force" not in res.output
    assert f"results in {out}/" in res.output


def test_track_demo_columns_are_si_with_their_units(fmu_path):
    res = runner.invoke(app, ["track-demo", "--fmu", str(fmu_path("Track"))])
    assert res.exit_code == 0, res.output
    header = next(ln for ln in res.output.splitlines() if "kappa" in ln)
    for col in ("t [s]", "s [m]", "kappa [1/m]", "R [m]", "phi_se [rad]", "cant [m]"):
        assert col in header, header
    assert "[ft]" not in res.output and "[in]" not in res.output
    # past the spiral: the 10 deg curve's radius, R = 50 ft / sin(D/2) (100 ft chord), and
    # the cant height h = spacing * sin(phi_se) is the track's 6 in = 0.1524 m
    last = next(ln for ln in reversed(res.output.splitlines()) if ln.startswith("│"))
    cells = [c.strip() for c in last.strip("│ ").split("│")]
    assert abs(float(cells[3]) - 50 * 0.3048 / math.sin(math.radians(5.0))) < 0.05, last
    assert abs(float(cells[5]) - 0.1524) < 1e-4, last


def test_track_demo_with_a_broken_fmu_is_a_user_mistake(tmp_path):
    broken = tmp_path / "Track.fmu"
    broken.write_bytes(b"not a zip")
    res = runner.invoke(app, ["track-demo", "--fmu", str(broken)])
    assert res.exit_code == 2
    assert res.stderr.startswith(f"railcosim track-demo: track: {broken}")
