"""``pip install .`` in a fresh venv pulls what running needs and no test or lint tool,
and installs what running needs from any folder (the scenarios, parameter sets, sources
the FMU build reads).

pip resolves the install without doing it (``--dry-run --report``); the test
reads the list of distributions it would install. cmake is there because FMPy
itself requires it (FMPy's own metadata), not because railcosim asks for it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TOOLS = {"pytest", "ruff", "libcosimpy"}


@pytest.mark.slow
def test_plain_install_pulls_no_test_tool(tmp_path):
    venv.create(tmp_path / "venv", with_pip=True)
    python = tmp_path / "venv" / "bin" / "python"
    report = tmp_path / "report.json"
    proc = subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--dry-run",
                           "--ignore-installed", "--report", str(report), str(REPO)],
                          capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        pytest.skip(f"pip could not resolve the install here: {proc.stderr.strip()[-300:]}")
    items = json.loads(report.read_text())["install"]
    names = {i["metadata"]["name"].lower(): i["metadata"] for i in items}
    assert "railcosim" in names and "fmpy" in names
    assert not TOOLS & set(names), sorted(TOOLS & set(names))
    if "cmake" in names:  # only through FMPy's own requirements
        wanting = [n for n, md in names.items()
                   if any(r.lower().startswith("cmake") and "extra ==" not in r
                          for r in md.get("requires_dist") or [])]
        assert wanting == ["fmpy"], wanting
    extras = names["railcosim"].get("requires_dist") or []
    assert any(r.startswith("pytest") and 'extra == "dev"' in r for r in extras)
    assert any(r.startswith("libcosimpy") and 'extra == "libcosim"' in r for r in extras)


def _wheel(tmp_path: Path) -> Path:
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                           "--wheel-dir", str(tmp_path / "wheel"), str(REPO)],
                          capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        pytest.skip(f"pip could not build the wheel here: {proc.stderr.strip()[-300:]}")
    return next((tmp_path / "wheel").glob("railcosim-*.whl"))


@pytest.mark.slow
def test_the_wheel_holds_every_scenario_and_what_building_the_fmus_reads(tmp_path):
    """What an installed railcosim runs from any folder: the scenario files (the paper's
    and the variants', with their parameter set), the vehicle parameter sets, the
    runtime's C sources and the schemas, under the package."""
    names = set(zipfile.ZipFile(_wheel(tmp_path)).namelist())
    wanted = {f"railcosim/{p.relative_to(REPO).as_posix()}"
              for p in (REPO / "scenarios").rglob("*.toml")}
    wanted |= {f"railcosim/fmus/{p.relative_to(REPO / 'fmus').as_posix()}"
               for p in (REPO / "fmus").rglob("*")
               if p.suffix in (".toml", ".c", ".h") and "__pycache__" not in p.parts}
    wanted |= {f"railcosim/orchestrator/report/{p.name}"
               for p in (REPO / "orchestrator" / "report").glob("*.json")}
    assert len(wanted) > 25 and not wanted - names, sorted(wanted - names)


@pytest.mark.slow
def test_installed_in_a_fresh_venv_demo_and_reproduce_run_from_an_empty_folder(tmp_path):
    """``pip install .`` (not editable), then in an empty folder: demo (which builds
    the FMUs first, there being none) and reproduce one paper run; none prints a
    traceback."""
    venv.create(tmp_path / "venv", with_pip=True)
    bin_dir = tmp_path / "venv" / "bin"
    proc = subprocess.run([str(bin_dir / "python"), "-m", "pip", "install", "--quiet",
                           str(REPO)], capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        pytest.skip(f"pip could not install here: {proc.stderr.strip()[-300:]}")
    empty = tmp_path / "empty"
    empty.mkdir()
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    for args in (["demo", "-q"], ["reproduce", "--only", "spiral_25ft", "-q"]):
        run = subprocess.run([str(bin_dir / "railcosim"), *args], cwd=empty, env=env,
                             capture_output=True, text=True, timeout=1800)
        assert run.returncode == 0, (args, run.stdout[-2000:], run.stderr[-2000:])
        assert "Traceback" not in run.stdout + run.stderr, args
        built_now = "building them first" in run.stderr
        assert built_now == (args[0] == "demo"), (args, run.stderr[-2000:])
    assert sorted(p.name for p in (empty / "build" / "fmus").glob("*.fmu")) == [
        "Track.fmu", "TrackIrregular.fmu", "Vehicle.fmu", "WheelRail.fmu"]
    assert (empty / "results" / "demo" / "summary.json").is_file()
    assert (empty / "results" / "reproduce" / "runs" / "spiral_25ft" / "summary.json").is_file()
