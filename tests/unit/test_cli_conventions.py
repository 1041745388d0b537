"""Conventions every ``railcosim`` subcommand keeps (issue 25 item 12, cli/app.py):
``-h`` as well as ``--help``; upper-case placeholders in the help; one error prefix,
``railcosim <command>: ``; Ctrl-C exits 130 with a line saying so.

No FMU is needed: every failure here is refused before anything runs.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from typer.main import get_command
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app

REPO = Path(__file__).resolve().parents[2]
DEMO = REPO / "scenarios" / "paper" / "conventional_new_aar.toml"
COMMANDS = sorted(get_command(app).commands)
runner = CliRunner()


def test_every_command_is_listed():
    assert {"build", "validate", "docs-interfaces", "track-demo", "run", "demo", "sweep",
            "reproduce", "contact-table", "export-ssp", "export-fmu",
            "stability"} <= set(COMMANDS)


@pytest.mark.parametrize("command", [[], *[[c] for c in COMMANDS]])
def test_dash_h_is_help(command):
    short, long = (runner.invoke(app, [*command, flag]) for flag in ("-h", "--help"))
    assert short.exit_code == 0, short.output
    assert short.output == long.output and short.output.startswith("Usage: railcosim")
    assert "-h, --help" in short.output


def _options_column(help_text: str) -> list[str]:
    """The left column (flags and placeholder) of every option line of a help page."""
    return [re.split(r"\s{2,}", ln.strip())[0] for ln in help_text.splitlines()
            if re.match(r"^\s{2}-", ln)]


@pytest.mark.parametrize("command", COMMANDS)
def test_help_placeholders_are_upper_case_metavars(command):
    text = runner.invoke(app, [command, "--help"]).output
    usage = text.splitlines()[0]
    for arg in re.findall(r"[{\[]([^\]}]+)[}\]]", usage):
        assert arg == arg.upper(), f"{command}: argument placeholder {arg!r} in {usage!r}"
    for col in _options_column(text):
        assert "<" not in col and ">" not in col, f"{command}: type placeholder in {col!r}"
        flags = [w for w in col.replace(",", " ").split() if w.startswith("-")]
        meta = col.split(flags[-1], 1)[1].strip() if flags else ""
        assert meta == meta.upper(), f"{command}: placeholder {meta!r} in {col!r}"


def _bad_inputs(tmp: Path) -> dict[str, list[str]]:
    blocker = tmp / "a_file"
    blocker.write_text("")
    (tmp / "empty").mkdir()
    return {
        "build": ["--out", str(blocker / "x")],
        "validate": [str(tmp / "nope.fmu"), "--scenario", str(tmp / "nope.toml")],
        "docs-interfaces": ["--path", str(tmp / "nope.md")],
        "track-demo": ["--fmu", str(blocker)],
        "run": [str(tmp / "nope.toml"), "--out", str(tmp / "o")],
        "demo": ["--set", "x", "--out", str(tmp / "o")],
        "sweep": [str(tmp / "nope.toml"), "--vary", "track.spiral=25ft,50ft", "--out",
                  str(tmp / "o")],
        "reproduce": ["--report-only", "--out", str(tmp / "empty")],
        "contact-table": ["--wheel", str(tmp / "nope.prw"), "--rail", "worn_rail", "-o",
                          str(tmp / "t.csv")],
        "export-ssp": [str(tmp / "nope.toml"), "-o", str(tmp / "s.ssp")],
        "export-fmu": [str(tmp / "nope.toml"), "-o", str(tmp / "s.fmu")],
        "stability": [str(tmp / "nope.toml"), "--out", str(tmp / "o")],
    }


def test_every_failure_starts_with_railcosim_and_the_command(tmp_path):
    cases = _bad_inputs(tmp_path)
    assert set(cases) == set(COMMANDS)  # a new command gets a case here
    for command, args in cases.items():
        res = runner.invoke(app, [command, *args])
        assert res.exit_code == 2, (command, res.output)
        assert res.stderr.startswith(f"railcosim {command}: "), (command, res.stderr)
        assert "Traceback" not in res.output


@pytest.mark.parametrize(("command", "target", "args"), [
    ("stability", "railcosim.orchestrator.study.scenario.load_scenario", [str(DEMO)]),
    ("contact-table", "railcosim.fmus.wheelrail.preprocessing.geometry.build_table",
     ["--wheel", "new_aar", "--rail", "worn_rail", "--y-max-mm", "3", "-o", "{tmp}/t.csv"]),
    ("build", "railcosim.fmus.buildtools.fmu_build.build_all", ["--out", "{tmp}/fmus"]),
])
def test_ctrl_c_exits_130_with_a_message(monkeypatch, tmp_path, command, target, args):
    def interrupted(*_a, **_k):
        raise KeyboardInterrupt

    monkeypatch.setattr(target, interrupted)
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if command == "stability":
        args += ["--out", str(tmp_path / "o")]
    res = runner.invoke(app, [command, *args])
    assert res.exit_code == 130, res.output
    assert res.stderr == (f"railcosim {command}: interrupted (Ctrl-C) before it finished; "
                          "outputs it had not written yet are missing\n")
