"""The demo system under two generic fixed-step masters, against railcosim's master.

- libcosim's own master (``--engine libcosim``: the scenario's SSP package,
  libcosim's initialisation, fixed 0.5 ms, Jacobi);
- the whole system as one FMU (``railcosim export-fmu``: fmpy's container FMU,
  fixed 0.5 ms) run the way a user runs it, ``fmpy simulate``.

The reference is railcosim's own master (mode-change rollback). The targets are
those of the project's plan: the leading outer wheel's lateral force within 1 %
(libcosim) and 2 % (container) of the reference at the end and at its peak. They
hold because no algebraic loop crosses an FMU boundary (the massless rails are
WheelRail's state, model.md §4.1): with the first cut's rail-velocity loop
between Track and WheelRail both generic masters missed them by far
(+4 % at the libcosim peak, 19.4 kN against 1.5 kN in the container at 0.5 s).
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from railcosim.orchestrator.report.columns import lateral_force_column, outer_side
from railcosim.orchestrator.study.runner import run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

pytestmark = pytest.mark.slow

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios/paper/conventional_new_aar.toml"
H = 0.5e-3


def _scenario(fmu_path, **overrides: str):
    sc = load_scenario(SCENARIO, overrides)
    return sc.with_updates(fmu_paths={"track": fmu_path("Track"),
                                      "wheelrail": fmu_path("WheelRail"),
                                      "vehicle": fmu_path("Vehicle")})


def _lead(sc, columns) -> tuple[np.ndarray, np.ndarray]:
    """(t, lateral force of the leading outer wheel, flanging positive)."""
    name, sign = lateral_force_column(columns, outer_side(sc.track.hand))
    return np.asarray(columns["t_s"]), sign * np.asarray(columns[name])


def _fmpy_simulate(fmu: Path, stop: float, outputs: list[str], csv_path: Path,
                   start_values: dict[str, float] | None = None):
    """``fmpy simulate`` in a fresh interpreter, as a user runs it."""
    cmd = [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())",
           "simulate", str(fmu), "--stop-time", repr(stop), "--output-file", str(csv_path),
           "--output-variables", *outputs]
    for k, v in (start_values or {}).items():
        cmd += ["--start-values", k, repr(v)]
    # a user's shell: not the variable railcosim's FmuInstance set in this process
    env = {k: v for k, v in os.environ.items() if k != "RAILCOSIM_FMU_STDERR"}
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900, env=env)


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    return {name: np.array([float(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


# ------------------------------------------------------------------ libcosim
@pytest.fixture(scope="module")
def first_2s(fmu_path):
    sc = _scenario(fmu_path, **{"run.t_end": '"2 s"'})
    return sc, run_scenario(sc), run_scenario(sc, engine="libcosim")


def test_libcosim_runs_the_demo_from_its_ssp_package(first_2s):
    _sc, _ref, lc = first_2s
    s = lc.summary
    assert s["complete"] and s["steps"]["accepted"] == round(2.0 / H)
    assert s["steps"]["min_step_s"] == s["steps"]["max_step_s"] == pytest.approx(H)
    assert all(np.all(np.isfinite(v)) for v in lc.columns.values())


def test_libcosim_matches_railcosims_master_on_the_first_2s(first_2s):
    sc, ref, lc = first_2s
    t_r, y_r = _lead(sc, ref.columns)
    t_l, y_l = _lead(sc, lc.columns)
    peak_r = ref.summary["leading_outer_wheel"]["lateral_force_peak_N"]
    peak_l = lc.summary["leading_outer_wheel"]["lateral_force_peak_N"]
    end_r = np.mean(y_r[t_r >= 1.75])
    end_l = np.mean(y_l[t_l >= 1.75])
    print(f"leading outer wheel lateral force: peak {peak_l:.1f} N (libcosim) vs "
          f"{peak_r:.1f} N; mean over 1.75-2 s {end_l:.1f} N vs {end_r:.1f} N")
    assert peak_l == pytest.approx(peak_r, rel=0.01)
    assert end_l == pytest.approx(end_r, rel=0.01)
    # the wheelsets' lateral histories: the Jacobi scheme's one-step lag of the forces
    # (first order in h, V-19 expands them about the state they were evaluated at)
    for ws in range(1, 5):
        name = f"vehicle.y_ws[{ws}]"
        y_ref = np.interp(lc.columns["t_s"], ref.columns["t_s"], ref.columns[name])
        span = float(np.ptp(ref.columns[name])) or 1.0
        assert np.max(np.abs(lc.columns[name] - y_ref)) <= 2.5e-3 * span, name
    # flange contact: the mode is committed at step ends from the inputs of the step's
    # start and recorded one step late; wheelset 2 grazes the flange at 7 mm/s, where
    # 3 ms are 21 um (0.25 % of its 8.2 mm excursion)
    for ws_l, ws_r in zip(lc.summary["wheelsets"], ref.summary["wheelsets"], strict=True):
        a, b = ws_l["first_two_point_time_s"], ws_r["first_two_point_time_s"]
        assert (a is None) == (b is None)
        if a is not None:
            assert abs(a - b) <= 6 * H + 1e-9


# ------------------------------------------------------------------ container
LEAD_OUTPUTS = ["wheelrail.Y_L[1]", "wheelrail.Y_R[1]", "wheelrail.mode[1]",
                "vehicle.y_ws[1]", "vehicle.y_ws[4]"]


@pytest.fixture(scope="module")
def container(fmu_path, tmp_path_factory):
    from railcosim.orchestrator.exchange.container_export import export_container

    sc = _scenario(fmu_path, **{"run.t_end": '"0.5 s"'})
    fmu = export_container(sc, tmp_path_factory.mktemp("container") / "system.fmu")
    return sc, fmu


def test_container_exposes_the_scenario_and_validates(container):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    sc, fmu = container
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    by_name = {v.name: v for v in md.modelVariables}
    for side in "LR":
        for i in range(1, 5):
            assert by_name[f"wheelrail.Y_{side}[{i}]"].causality == "output"
    for i in range(1, 5):
        assert by_name[f"wheelrail.mode[{i}]"].causality == "output"
        assert by_name[f"vehicle.y_ws[{i}]"].causality == "output"
    assert float(by_name["wheelrail.mu"].start) == sc.friction
    assert float(by_name["vehicle.speed"].start) == pytest.approx(sc.speed_m_s)
    assert float(by_name["track.spiral_length"].start) == pytest.approx(sc.track.spiral_length_m)
    assert by_name["vehicle.truck_design"].start == sc.truck
    de = md.defaultExperiment
    assert float(de.stepSize) == H and float(de.stopTime) == pytest.approx(0.5)
    # the demo's 32 connection rows, the contact derivatives among them, Vehicle's first
    import json
    import zipfile

    from railcosim.orchestrator.cosim.connections import DEFAULT_CONNECTIONS

    with zipfile.ZipFile(fmu) as zf:
        conf = json.loads(zf.read("resources/container.json"))
    made = [c for c in DEFAULT_CONNECTIONS if not c.input.startswith(("y_irr", "v_irr"))]
    assert len(conf["connections"]) == len(made) == 30  # the optional ones included
    names = [c["name"] for c in conf["components"]]
    assert names == ["vehicle", "track", "wheelrail"]
    src = [c["srcComponent"] for c in conf["connections"]]
    assert src == sorted(src)
    vehicle_md = read_model_description(str(sc.fmu_paths["vehicle"]))
    dvy = [v.valueReference for v in vehicle_md.modelVariables
           if v.name.startswith("dFy_dvy_ws[")]
    assert any(c["dstComponent"] == 0 and c["dstValueReferences"] == dvy
               for c in conf["connections"])


def test_container_force_matches_railcosims_master_over_half_a_second(container, tmp_path):
    sc, fmu = container
    proc = _fmpy_simulate(fmu, 0.5, LEAD_OUTPUTS, tmp_path / "out.csv")
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = _read_csv(tmp_path / "out.csv")
    assert res["time"][-1] == pytest.approx(0.5)
    ref = run_scenario(sc)
    t_c, y_c = _lead(sc, {"t_s": res["time"], **res})
    t_r, y_r = _lead(sc, ref.columns)
    peak_r = ref.summary["leading_outer_wheel"]["lateral_force_peak_N"]
    peak_c = float(np.max(np.abs(y_c)))
    print(f"leading outer wheel lateral force at 0.5 s: {y_c[-1]:.1f} N (container) vs "
          f"{y_r[-1]:.1f} N; peak {peak_c:.1f} N vs {peak_r:.1f} N")
    assert y_c[-1] == pytest.approx(y_r[-1], rel=0.02)
    assert peak_c == pytest.approx(peak_r, rel=0.02)


# ------------------------------------------------------------------ tangent track
def _centred(y_ws: list[np.ndarray], y_l: np.ndarray, y_r: np.ndarray) -> None:
    """No lateral motion and mirror-equal wheel forces (railcosim's master: y = 0 exactly)."""
    assert max(float(np.max(np.abs(y))) for y in y_ws) < 1e-6
    assert np.max(np.abs(y_l - y_r)) <= 1e-6 * max(1.0, float(np.max(np.abs(y_l))))


def test_tangent_track_stays_centred_under_libcosim(fmu_path):
    sc = _scenario(fmu_path, **{"track.layout": '"tangent"', "run.t_end": '"0.5 s"'})
    cols = run_scenario(sc, engine="libcosim").columns
    _centred([cols[f"vehicle.y_ws[{i}]"] for i in range(1, 5)], cols["wheelrail.Y_L[1]"],
             cols["wheelrail.Y_R[1]"])


def test_tangent_track_stays_centred_in_the_container(fmu_path, tmp_path):
    from railcosim.orchestrator.exchange.container_export import export_container

    sc = _scenario(fmu_path, **{"track.layout": '"tangent"', "run.t_end": '"0.5 s"'})
    fmu = export_container(sc, tmp_path / "tangent.fmu")
    proc = _fmpy_simulate(fmu, 0.5, LEAD_OUTPUTS, tmp_path / "out.csv")
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = _read_csv(tmp_path / "out.csv")
    _centred([res["vehicle.y_ws[1]"], res["vehicle.y_ws[4]"]], res["wheelrail.Y_L[1]"],
             res["wheelrail.Y_R[1]"])


def test_container_with_a_parameter_out_of_range_says_which(container, tmp_path):
    """The nested FMU's error reaches the user of ``fmpy simulate`` (the container
    drops nested log messages; the FMU also writes its first error to stderr)."""
    _sc, fmu = container
    proc = _fmpy_simulate(fmu, 0.01, LEAD_OUTPUTS, tmp_path / "out.csv",
                          start_values={"track.spiral_length": -3.0})
    assert proc.returncode != 0
    assert "FMU error: Track (instance 'track') in fmi2ExitInitializationMode: exit " \
        "initialization mode: spiral_length = -3.0 m; allowed: > 0" in proc.stderr
    # the scenario file says the same, from the same table row (docs/interfaces.md)
    from railcosim.orchestrator.errors import ScenarioError
    from railcosim.orchestrator.study.scenario import load_scenario

    allowed = "allowed: > 0 and <= 2000 m"
    assert allowed in proc.stderr
    with pytest.raises(ScenarioError, match=allowed):
        load_scenario(_sc.source, {"track.spiral": '"-3 m"'})
