"""fmu-manipulation-toolbox 2.0's container FMU around the three FMUs (slow, optional).

Installs fmu-manipulation-toolbox if it is missing and skips, with the reason, where
it cannot be had. Its SSP reader takes components and connections only (the
scenario's parameters do not reach the FMUs, and no output is exposed); the JSON
description written by ``fmucontainer_host.py`` from the same package carries the
parameters as start values (docs/interfaces.md, "Other hosts"). The container is run
under ``fmpy simulate``.
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from railcosim.orchestrator.exchange.ssp import export_ssp
from railcosim.orchestrator.study.runner import build_system
from railcosim.orchestrator.study.scenario import load_scenario

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import fmucontainer_host  # noqa: E402
import host_setup  # noqa: E402

DEMO = HERE.parents[1] / "scenarios/paper/conventional_new_aar.toml"
H = 0.5e-3
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def fmucontainer() -> Path:
    why = host_setup.ensure_package("fmu_manipulation_toolbox",
                                    host_setup.FMU_MANIPULATION_TOOLBOX)
    if why:
        pytest.skip(why)
    return Path(sys.executable).parent / "fmucontainer"


def _build(exe: Path, description: Path) -> None:
    proc = subprocess.run([str(exe), "-container", f"{description.name}:{H}",
                           "-fmu-directory", str(description.parent)],
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]


def _simulate(fmu: Path, out_csv: Path, names: list[str], stop: float) -> dict[str, np.ndarray]:
    cmd = [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())",
           "simulate", str(fmu), "--stop-time", repr(stop), "--output-interval", repr(H),
           "--output-file", str(out_csv)] + (["--output-variables", *names] if names else [])
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    with out_csv.open() as fh:
        rows = list(csv.reader(fh))
    return {n: np.array([float(r[k]) for r in rows[1:]]) for k, n in enumerate(rows[0])}


def test_the_json_description_carries_the_scenarios_parameters(fmucontainer, tmp_path):
    sc = load_scenario(DEMO, {"track.tangent": '"50 ft"', "vehicle.speed": '"40 ft/s"'})
    ssp = export_ssp(sc, build_system(sc), tmp_path / "s.ssp")
    outputs = ["vehicle.s_station[1]", "vehicle.V", "wheelrail.Y_R[1]"]
    desc = fmucontainer_host.description(ssp, tmp_path / "c", outputs, H)
    _build(fmucontainer, desc)
    cols = _simulate(desc.parent / "system.fmu", tmp_path / "out.csv",
                     [fmucontainer_host.exposed_name(n) for n in outputs], 10 * H)
    v = 40 * 0.3048
    np.testing.assert_allclose(cols["vehicle_V"], v, rtol=1e-12)
    np.testing.assert_allclose(cols["vehicle_s_station_1"], 50 * 0.3048 + v * cols["time"],
                               rtol=1e-12)
    assert np.all(np.isfinite(cols["wheelrail_Y_R_1"]))


def test_the_ssp_route_builds_and_runs_on_the_fmus_defaults(fmucontainer, tmp_path):
    """``fmucontainer -container system.ssp``: builds and runs (exit 0); it exposes no
    variable, so nothing can be compared; the FMUs run on their defaults."""
    sc = load_scenario(DEMO)
    export_ssp(sc, build_system(sc), tmp_path / "system.ssp")
    proc = subprocess.run([str(fmucontainer), "-container", f"system.ssp:{H}",
                           "-fmu-directory", str(tmp_path)],
                          capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    cols = _simulate(tmp_path / "system.fmu", tmp_path / "out.csv", [], 10 * H)
    assert cols["time"][-1] == pytest.approx(10 * H)
