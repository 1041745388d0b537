"""Build the fake FMUs of ``fake_slaves.py`` with the project's build steps.

``build_fakes(dest)`` stages ``fmus/common`` and ``fake_slaves.py`` as the package
``railcosim_fakes_fmu``, packs ``FakeVehicle.fmu``, ``FakeWheelRail.fmu`` and
``FakeLoopVehicle.fmu`` with pythonfmu (the project's entry script and binary) and
writes their modelDescription from the variable tables (units, dependencies).
"""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

from railcosim.fmus.buildtools import fmu_build
from railcosim.fmus.buildtools.registry import FmuSpec

HERE = Path(__file__).resolve().parent
SPECS = (
    FmuSpec("FakeVehicle", "fakes", "fake_slaves", "FakeVehicleSlave",
            "fake vehicle with closed-form lateral motion"),
    FmuSpec("FakeWheelRail", "fakes", "fake_slaves", "FakeWheelRailSlave",
            "fake contact with a mode switch at the flange clearance"),
    FmuSpec("FakeLoopVehicle", "fakes", "fake_slaves", "FakeLoopVehicleSlave",
            "fake vehicle whose wheel loads depend on the contact forces"),
)


def _stage(stage: Path) -> Path:
    pkg = stage / "railcosim_fakes_fmu"
    if not pkg.exists():
        pkg.mkdir(parents=True)
        (pkg / "__init__.py").write_text('"""fake FMUs for railcosim tests."""\n')
        shutil.copytree(fmu_build.FMUS_DIR / "common", pkg / "common",
                        ignore=shutil.ignore_patterns("__pycache__"))
        (pkg / "fakes").mkdir()
        (pkg / "fakes" / "__init__.py").write_text("")
        shutil.copy(HERE / "fake_slaves.py", pkg / "fakes" / "fake_slaves.py")
    return pkg


def build_fakes(dest: Path) -> dict[str, Path]:
    """Build the fake FMUs into ``dest``; returns identifier -> path."""
    dest = Path(dest)
    stage = dest / "stage"
    pkg = _stage(stage)
    if str(stage) not in sys.path:
        sys.path.insert(0, str(stage))
    module = importlib.import_module("railcosim_fakes_fmu.fakes.fake_slaves")
    out = {}
    for spec in SPECS:
        script = stage / f"{spec.identifier}.py"
        script.write_text(fmu_build.entry_script(spec, "railcosim_fakes_fmu"))
        raw_dir = dest / f"raw_{spec.identifier}"
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        proc = subprocess.run([sys.executable, "-c", fmu_build._BUILDER, str(script),
                               str(raw_dir), str(pkg)], capture_output=True, text=True,
                              env=env, cwd=stage)
        if proc.returncode != 0:
            raise RuntimeError(f"building {spec.identifier} failed:\n{proc.stderr}")
        table = getattr(module, spec.slave_class).VARIABLES
        final = dest / f"{spec.identifier}.fmu"
        fmu_build._repack(spec, table, raw_dir / f"{spec.identifier}.fmu", final, "0.0.0")
        out[spec.identifier] = final
    return out


def track_fmu(tmp: Path) -> Path:
    """The project's Track.fmu (built one if present, else built into ``tmp``)."""
    built = Path(__file__).resolve().parents[2] / "build" / "fmus" / "Track.fmu"
    if built.is_file():
        return built
    return fmu_build.build_all(Path(tmp), ["Track"])[0]
