"""A role FMU file that is missing, not a zip file, or damaged inside (one entry's
compressed data changed, the central directory intact): every command that reads
it names that file and its cause in one problem, blames no other FMU, exits 2 (a
user's mistake) and prints no traceback; ``railcosim validate`` calls the damaged
one not compliant, as the run refuses it.
"""

from __future__ import annotations

import shutil
import struct
import zipfile
from pathlib import Path

import pytest
from typer.testing import CliRunner

from railcosim.fmus.buildtools.fmu_validate import validate
from railcosim.orchestrator.cli import app

REPO = Path(__file__).resolve().parents[2]
BASE = REPO / "scenarios" / "paper" / "spiral_25ft.toml"


def damage_entry(src: Path, dst: Path, suffix: str) -> str:
    """Copy ``src`` to ``dst`` with 64 bytes inverted in the middle of the compressed data
    of the first deflated entry ending in ``suffix``; returns the entry's name."""
    shutil.copy(src, dst)
    with zipfile.ZipFile(dst) as zf:
        info = next(i for i in zf.infolist() if i.filename.endswith(suffix)
                    and i.compress_type == zipfile.ZIP_DEFLATED and i.compress_size > 1000)
    data = bytearray(dst.read_bytes())
    n, extra = struct.unpack("<HH", data[info.header_offset + 26:info.header_offset + 30])
    middle = info.header_offset + 30 + n + extra + info.compress_size // 2
    data[middle:middle + 64] = bytes(b ^ 0xFF for b in data[middle:middle + 64])
    dst.write_bytes(data)
    return info.filename


@pytest.fixture(scope="module")
def broken(fmu_path, tmp_path_factory) -> dict[str, tuple[Path, str]]:
    """kind -> (a broken Vehicle FMU path, the text naming its cause)."""
    d = tmp_path_factory.mktemp("broken")
    (d / "truncated.fmu").write_bytes(fmu_path("Vehicle").read_bytes()[:3000])
    entry = damage_entry(fmu_path("Vehicle"), d / "damaged.fmu", "Vehicle.so")
    return {"missing": (d / "Gone.fmu", "Gone.fmu does not exist"),
            "not_zip": (d / "truncated.fmu", "not a readable FMU archive"),
            "damaged": (d / "damaged.fmu", f"damaged archive: entry '{entry}'")}


def scenario(tmp_path: Path, fmu_path, vehicle: Path) -> Path:
    text = BASE.read_text() + "".join(
        f'\n[fmu.{role}]\npath = "{path}"\n'
        for role, path in (("vehicle", vehicle), ("track", fmu_path("Track")),
                           ("wheelrail", fmu_path("WheelRail"))))
    path = tmp_path / "broken_vehicle.toml"
    path.write_text(text)
    return path


COMMANDS = {
    "run": ["run", "{sc}", "--out", "{tmp}/out", "-q"],
    "run-libcosim": ["run", "{sc}", "--engine", "libcosim", "--out", "{tmp}/out", "-q"],
    "export-ssp": ["export-ssp", "{sc}", "--out", "{tmp}/x.ssp"],
    "export-fmu": ["export-fmu", "{sc}", "--out", "{tmp}/x.fmu"],
    "validate": ["validate", "--scenario", "{sc}"],
    "stability": ["stability", "{sc}", "--out", "{tmp}/st", "--n-speeds", "2", "--no-plots"],
}


@pytest.mark.parametrize("kind", ["missing", "not_zip", "damaged"])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_one_problem_naming_the_file_and_no_other_fmu(broken, fmu_path, tmp_path, kind,
                                                      command):
    vehicle, cause = broken[kind]
    sc = scenario(tmp_path, fmu_path, vehicle)
    args = [a.format(sc=sc, tmp=tmp_path) for a in COMMANDS[command]]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    errors = "\n".join(ln for ln in res.output.splitlines()  # validate: the built ones too
                       if ln.strip() and not ln.startswith("note") and ": compliant (" not in ln)
    assert cause in errors and "vehicle" in errors, res.output
    assert "track" not in errors and "wheelrail" not in errors, res.output
    assert len(errors.splitlines()) <= 2, res.output  # a heading and the one problem at most


def test_validate_refuses_a_damaged_archive_the_run_cannot_unpack(broken, fmu_path):
    vehicle, cause = broken["damaged"]
    verdict = validate(vehicle)
    assert not verdict.compliant and cause in verdict.problems[0], verdict.problems
    res = CliRunner().invoke(app, ["validate", str(vehicle), str(fmu_path("Track"))])
    assert res.exit_code == 1
    assert f"{vehicle.name}: NOT compliant, 1 problem(s):" in res.output
    assert f"{fmu_path('Track').name}: compliant (" in res.output
