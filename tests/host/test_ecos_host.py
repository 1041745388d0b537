"""ecos (ecospy 0.7.2), a C++ co-simulation engine, on the exported SSP package (slow, optional).

Installs ecospy if it is missing and skips, with the reason, where it cannot be had
(no network, no libtbb12). ecos applies an SSP parameter set only when ``init()`` is
given its name (ecos's simulation.cpp); the export names every component's set after
the scenario, so one name applies all three, and the FMUs' defaults are the demo's
operating point, so the plain ``init()`` runs the demo too (docs/interfaces.md,
"Other hosts"). Targets against railcosim's master on the demo (issue 22): first
two-point contact times within 2 ms (met at a 0.25 ms step), steady force of the
leading outer wheel within 0.01 %.
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from railcosim.orchestrator.exchange.ssp import export_ssp, parameter_set_name
from railcosim.orchestrator.study.runner import build_system
from railcosim.orchestrator.study.scenario import load_scenario

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1] / "benchmarks"))
import host_setup  # noqa: E402

DEMO = HERE.parents[1] / "scenarios/paper/conventional_new_aar.toml"
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def ecos():
    why = host_setup.ecos_ready()
    if why:
        pytest.skip(why)


def _ecos(ssp: Path, out: Path, t_end: float, record: list[str], parameter_set=None):
    extra = ["--parameter-set", parameter_set] if parameter_set else []
    proc = subprocess.run([sys.executable, str(HERE / "ecos_host.py"), str(ssp), str(out),
                           "--t-end", repr(t_end), *extra, "--record", *record],
                          capture_output=True, text=True, timeout=3600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return np.load(out)


@pytest.mark.usefixtures("ecos")
def test_the_named_parameter_set_reaches_every_component_and_plain_init_none(tmp_path):
    """A scenario off the defaults: with the scenario's name ecos applies all three
    components' parameters; plain init() applies none (ecos's own behaviour)."""
    sc = load_scenario(DEMO, {"track.tangent": '"50 ft"', "vehicle.speed": '"40 ft/s"',
                              "contact.friction": "0.25"})
    ssp = export_ssp(sc, build_system(sc), tmp_path / "s.ssp")
    record = ["vehicle::s_station[1]", "vehicle::V", "wheelrail::V"]
    h = 0.5e-3
    named = _ecos(ssp, tmp_path / "n.npz", 2 * h, record, parameter_set_name(sc))
    plain = _ecos(ssp, tmp_path / "p.npz", 2 * h, record)
    v = 40 * 0.3048
    np.testing.assert_allclose(named["values"][0], [50 * 0.3048 + v * h, v, v], rtol=1e-12)
    v0 = 45 * 0.3048  # the FMUs' defaults (common/operating_point.py)
    np.testing.assert_allclose(plain["values"][0], [100 * 0.3048 + v0 * h, v0, v0], rtol=1e-12)


@pytest.mark.usefixtures("ecos")
def test_ecos_command_line_runs_the_ssp(tmp_path):
    """The ``ecos`` program (C++, no Python of its own) on the package: exit 0 and
    finite outputs; it gets libpython preloaded only while the FMUs cannot load it
    themselves (host_setup.preload_env)."""
    sc = load_scenario(DEMO)
    system = build_system(sc)
    ssp = export_ssp(sc, system, tmp_path / "demo.ssp")
    env = host_setup.preload_env([Path(c.path) for c in system.components.values()])
    exe = host_setup.ecos_binaries()["ecos"]
    proc = subprocess.run([str(exe), "simulate", "--path", str(ssp), "--stepSize", "0.0005",
                           "--stopTime", "0.05", "--parameterSet", parameter_set_name(sc)],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=1200)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    with (tmp_path / "demo.csv").open() as fh:
        rows = list(csv.reader(fh))
    head = [h.strip() for h in rows[0]]
    col = next(i for i, h in enumerate(head) if "Y_R[1]" in h)
    values = [float(r[col]) for r in rows[1:]]
    assert len(values) >= 99 and all(math.isfinite(x) for x in values)
    assert values[-1] > 100.0  # the leading wheel's lateral force is building up (N)


@pytest.mark.usefixtures("ecos")
def test_ecos_proxyfmu_runs_each_fmu_in_its_own_process(tmp_path):
    """Every FMU in ecos's out-of-process ``proxyfmu`` (a process without Python,
    given no preload when the FMUs load libpython themselves): the run and every
    proxy exit 0. Without the CSV record: with it ecos 0.7.2's parent dies decoding
    a proxied step's reply (docs/interfaces.md, "ecos")."""
    import host_matrix

    sc = load_scenario(DEMO)
    system = build_system(sc)
    ssp = host_matrix._proxied(export_ssp(sc, system, tmp_path / "demo.ssp"))
    env = host_setup.preload_env([Path(c.path) for c in system.components.values()])
    exe = host_setup.ecos_binaries()["ecos"]
    proc = subprocess.run([str(exe), "simulate", "--path", str(ssp), "--stepSize", "0.0005",
                           "--stopTime", "0.05", "--noCsv"],
                          capture_output=True, text=True, cwd=tmp_path, env=env, timeout=1200)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-3000:]
    for name in system.components:
        assert f"External process for instance '{name}' returned with status 0" in text, \
            text[-3000:]


@pytest.mark.usefixtures("ecos")
def test_ecos_plain_init_matches_the_master_on_the_demo(tmp_path):
    """Issue 22's targets for ecos's plain ``init()`` on the exported demo: first
    two-point contacts within 2 ms of railcosim's master's located instants, steady
    force within 0.01 %. At a 0.25 ms step (at 0.5 ms wheelset 2 comes 2.42 ms late,
    a Jacobi master's lag on the slow flange approach: docs/interfaces.md, "Host
    matrix"); never before the located instant."""
    import host_matrix

    from railcosim.orchestrator.study.runner import run_scenario

    sc = load_scenario(DEMO)
    ref = run_scenario(sc).summary
    got = host_matrix.run_host("ecos", sc, tmp_path, step_s=0.25e-3)[0].summary
    for ws_ref, ws in zip(ref["wheelsets"], got["wheelsets"], strict=True):
        t, t_ref = ws["first_two_point_time_s"], ws_ref["first_two_point_time_s"]
        assert t_ref - 1e-9 <= t <= t_ref + 2e-3
    lo_ref, lo = ref["leading_outer_wheel"], got["leading_outer_wheel"]
    assert lo["lateral_force_steady_N"] == pytest.approx(lo_ref["lateral_force_steady_N"],
                                                        rel=1e-4)
