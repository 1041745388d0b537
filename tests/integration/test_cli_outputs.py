"""Every subcommand checks its output location before working: exit 2, one line.

The subcommands and their options are read from the typer app (typer's own
click), so a new command
is covered as soon as it is registered: each option naming an output (``--out``,
``--output``, ``--plot``, ``--path``) is pointed in turn at a folder that cannot
be created (``/proc`` refuses new entries, even to root). A command with no
output option must be listed in :data:`WRITES_NOTHING`; a required input this
test does not know how to give fails the test, naming it.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app

REPO = Path(__file__).resolve().parents[2]
SCENARIO = str(REPO / "scenarios" / "paper" / "conventional_new_aar.toml")
UNWRITABLE = Path("/proc/railcosim-no-such-dir")
OUTPUT_OPTIONS = {"out", "output", "plot", "path"}
WRITES_NOTHING = {"validate", "track-demo"}
#: values of required inputs, by parameter name
INPUTS = {"scenario": SCENARIO, "wheel": "new_aar", "rail": "worn_rail",
          "vary": "track.spiral=25ft,50ft"}

COMMANDS = typer.main.get_command(app).commands  # type: ignore[attr-defined]
runner = CliRunner()


def _flag(param) -> str:
    return max(param.opts, key=len)


def invocations(name: str, cmd, tmp: Path):
    """(the output option under test, argv) for each output option of ``cmd``."""
    outputs = [p for p in cmd.params if p.param_type_name == "option"
               and p.name in OUTPUT_OPTIONS]
    assert outputs or name in WRITES_NOTHING, (
        f"`railcosim {name}` has no output option ({OUTPUT_OPTIONS}) and is not in "
        "WRITES_NOTHING: classify it")
    base: list[str] = [name]
    for p in cmd.params:
        if p.name in OUTPUT_OPTIONS or not p.required:
            continue
        assert p.name in INPUTS, f"`railcosim {name}`: required {p.name!r}: add it to INPUTS"
        base += ([INPUTS[p.name]] if p.param_type_name == "argument"
                 else [_flag(p), INPUTS[p.name]])
    for target in outputs:
        argv = list(base)
        for p in outputs:
            suffix = ".md" if p.name == "path" else ".csv" if p.name == "output" else ""
            where = UNWRITABLE / f"x{suffix}" if p is target else tmp / f"{p.name}{suffix}"
            if p is target or p.required:
                argv += [_flag(p), str(where)]
        yield _flag(target), argv


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_subcommand_refuses_an_unwritable_output_with_one_line(name, tmp_path):
    for flag, argv in invocations(name, COMMANDS[name], tmp_path):
        res = runner.invoke(app, argv)
        assert isinstance(res.exception, SystemExit), (flag, argv, res.output, res.exception)
        assert res.exit_code == 2, (argv, res.output)
        lines = res.output.strip().splitlines()
        assert len(lines) == 1 and str(UNWRITABLE) in lines[0], (argv, res.output)
        assert "Traceback" not in res.output


def test_contact_table_creates_missing_parent_folders(tmp_path):
    out = tmp_path / "no" / "such" / "table.csv"
    res = runner.invoke(app, ["contact-table", "--wheel", "new_aar", "--rail", "worn_rail",
                              "-o", str(out), "--step-mm", "1.0"])
    assert res.exit_code == 0, res.output
    assert out.is_file() and out.with_suffix(".png").is_file()


def test_run_creates_missing_parent_folders(fake_scenario_file, tmp_path):
    out = tmp_path / "a" / "b" / "run"
    res = runner.invoke(app, ["run", str(fake_scenario_file(t_end=0.05)), "--out", str(out),
                              "--no-plots", "-q"])
    assert res.exit_code == 0, res.output
    assert json.loads((out / "summary.json").read_text())["complete"] is True
