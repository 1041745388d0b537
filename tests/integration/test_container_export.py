"""``railcosim export-fmu`` on the fake system: one FMU that fmpy validates and runs.

The fake Vehicle moves wheelset i laterally at a constant rate, so its lateral
displacement and the instant its fake contact switches to two-point are known in
closed form (conftest.SWITCH_TIMES). Run under ``fmpy simulate`` in a fresh
interpreter, as a user runs it, the container must reproduce them: the output
read after each fixed step is the one of the new time point (the container
copies the connections in dependency order after stepping every nested FMU), so
each mode change appears at the first step ending after its instant.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import DELAY, SWITCH_TIMES, Y_RATE
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app

H = 0.5e-3
OUTPUTS = [f"wheelrail.mode[{i}]" for i in range(1, 5)] + \
    [f"vehicle.y_ws[{i}]" for i in range(1, 5)] + ["wheelrail.Y_L[1]", "wheelrail.Y_R[1]"]


def _simulate(fmu, stop, out_csv, *extra):
    env = {k: v for k, v in os.environ.items() if k != "RAILCOSIM_FMU_STDERR"}
    cmd = [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())",
           "simulate", str(fmu), "--stop-time", repr(stop), "--output-file", str(out_csv),
           "--output-variables", *OUTPUTS, *extra]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)


@pytest.fixture(scope="module")
def fake_container(fake_fmus, tmp_path_factory):
    from conftest import SCENARIO

    d = tmp_path_factory.mktemp("fake_container")
    toml = d / "fake.toml"
    toml.write_text(SCENARIO.format(t_end=0.1, decimation=1, parameter_set="",
                                    **{k: str(v) for k, v in fake_fmus.items()}))
    fmu = d / "fake_system.fmu"
    res = CliRunner().invoke(app, ["export-fmu", str(toml), "-o", str(fmu)],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert f"{fmu.name}: compliant (" in res.output
    return fmu


def test_validate_agrees_with_export_fmus_check(fake_container):
    """The container passes every promise but the state ones (the role FMUs' promise;
    fmpy's container implements no fmi2GetFMUstate), as export-fmu said, with a unit on
    its own time variable too."""
    from fmpy import read_model_description

    from railcosim.fmus.buildtools.fmu_validate import validate

    verdict = validate(fake_container)
    assert verdict.compliant and verdict.container, verdict.problems
    res = CliRunner().invoke(app, ["validate", str(fake_container)], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert res.output.startswith(f"{fake_container.name}: compliant (")
    md = read_model_description(str(fake_container))
    assert not md.coSimulation.canGetAndSetFMUstate  # what it is, not what it is not
    time = next(v for v in md.modelVariables if v.name == "time")
    assert time.unit == "s" and "s" in {u.name for u in md.unitDefinitions}


def test_container_reproduces_the_closed_form_switching(fake_container, tmp_path):
    proc = _simulate(fake_container, 0.1, tmp_path / "out.csv")
    assert proc.returncode == 0, proc.stderr[-3000:]
    with (tmp_path / "out.csv").open() as fh:
        rows = list(csv.reader(fh))
    cols = {n: np.array([float(r[k]) for r in rows[1:]]) for k, n in enumerate(rows[0])}
    t = cols["time"]
    assert t[-1] == pytest.approx(0.1)
    assert np.allclose(np.diff(t)[np.diff(t) > 0], H)  # the fixed step, as recorded
    for i in range(1, 5):
        # the fake moves every wheelset toward -y at Y_RATE after its delay
        y_closed = -Y_RATE * np.maximum(t - (i - 1) * DELAY, 0.0)
        np.testing.assert_allclose(cols[f"vehicle.y_ws[{i}]"], y_closed, atol=1e-12)
        mode = cols[f"wheelrail.mode[{i}]"]
        t_switch = SWITCH_TIMES[i - 1]
        if t_switch > t[-1]:
            assert not mode.any()
            continue
        t_first = t[np.flatnonzero(mode != 0)[0]]
        assert t_switch <= t_first < t_switch + H


def test_container_parameter_changes_reach_the_nested_fmu(fake_container, tmp_path):
    """A start value set on the container is the nested FMU's parameter: a flange
    clearance twice as large delays wheelset 1's switch to twice the time."""
    proc = _simulate(fake_container, 0.1, tmp_path / "out.csv",
                     "--start-values", "wheelrail.y_fc", repr(2 * 0.008128))
    assert proc.returncode == 0, proc.stderr[-3000:]
    with (tmp_path / "out.csv").open() as fh:
        rows = list(csv.reader(fh))
    k = rows[0].index("wheelrail.mode[1]")
    mode = np.array([float(r[k]) for r in rows[1:]])
    assert not mode.any()  # 2 * 0.08128 s > 0.1 s


def test_container_declares_only_the_platforms_its_nested_fmus_have(fake_container):
    """fmpy ships the container host for darwin64, linux64 and win64; the archive keeps
    the host only for the platforms every nested FMU has a binary for."""
    import zipfile

    from railcosim.orchestrator.exchange.container_export import nested_platforms

    with zipfile.ZipFile(fake_container) as zf:
        names = zf.namelist()
    own = {n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2}
    nested = {n.split("/")[1] for n in names if n.startswith("resources/") and n.endswith(".so")}
    assert len(nested) == 3  # Track, WheelRail, Vehicle: each with a linux64 binary
    assert "linux64" in own and "darwin64" not in own
    assert own == nested_platforms(names)
