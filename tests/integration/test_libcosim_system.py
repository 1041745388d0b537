"""The three FMUs in libcosim (its own C++ master) against railcosim's master.

Same algorithm (fixed step, Jacobi transfer, no rollback, and libcosim's step
sizes ``(t+h)/1e9 - t/1e9``): the time histories are equal bit for bit, in this
process and from a fresh interpreter holding only libcosimpy and numpy. With
railcosim's exact ``h`` they differ by rounding. No algebraic loop crosses an FMU
boundary (the massless rails are WheelRail's state, model.md §4.1), so the Jacobi
scheme carries the forces without a step-frequency oscillation, and against the
rollback run the figures of merit agree within 1 % (docs/interfaces.md, "Other
masters: libcosim").
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from railcosim.orchestrator.engines.libcosim_cosim import (
    as_result,
    jacobi_master,
    libcosim_spec,
    output_columns,
    run_libcosim,
)
from railcosim.orchestrator.study.runner import build_system, run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "host"))
from libcosim_jacobi import ensure_libcosim_venv, record_columns, run_jacobi  # noqa: E402

SCENARIO = REPO / "scenarios/paper/conventional_new_aar.toml"
VENV = REPO / "build" / "libcosim_venv"
T_SHORT = 0.1  # 200 steps of 0.5 ms: into the first flange contact transient


@pytest.fixture(scope="module")
def scenario(fmu_path):
    sc = load_scenario(SCENARIO)
    return sc.with_updates(fmu_paths={"track": fmu_path("Track"),
                                      "wheelrail": fmu_path("WheelRail"),
                                      "vehicle": fmu_path("Vehicle")})


def _both(sc, t_end, columns_of=record_columns, libcosim_steps=True):
    """railcosim's Jacobi run and the libcosim spec for the same start."""
    m = jacobi_master(build_system(sc), libcosim_steps=libcosim_steps)
    m.setup()
    cols = columns_of(m)
    spec = libcosim_spec(m, t_end, cols)
    ours = run_jacobi(m, t_end, cols)
    return m, cols, spec, ours


def _agree(a: dict, b: dict, names: list[str], rtol: float = 0.0) -> float:
    assert a["error"] == "" and b["error"] == ""
    assert a["values"].shape == b["values"].shape
    np.testing.assert_allclose(a["t"], b["t"], rtol=0, atol=1e-12)
    scale = np.maximum(np.abs(a["values"]).max(axis=0), 1e-300)
    err = np.abs(a["values"] - b["values"]).max(axis=0) / scale
    worst = int(np.argmax(err))
    assert err[worst] <= rtol, f"{names[worst]} differs by {err[worst]:.3g} of its range"
    return float(err[worst])


@pytest.fixture(scope="module")
def short(scenario):
    m, cols, spec, ours = _both(scenario, T_SHORT)
    m.close()
    return cols, spec, ours


def test_libcosim_matches_the_jacobi_master_in_process(short):
    cols, spec, ours = short
    theirs = run_libcosim(spec)
    assert ours["steps"] == theirs["steps"] == round(T_SHORT / 0.5e-3)
    _agree(ours, theirs, [f"{r}.{w}[{i + 1}]" for r, w, i in cols])


def test_libcosim_from_a_fresh_interpreter_with_only_libcosimpy_and_numpy(scenario,
                                                                          monkeypatch):
    # without numba there, the FMUs use their numpy paths (fmus/common/jit.py): so do ours
    monkeypatch.setenv("RAILCOSIM_JIT", "0")
    m, cols, spec, ours = _both(scenario, T_SHORT)
    m.close()
    python = ensure_libcosim_venv(VENV)  # created once (~10 s), then reused
    theirs = run_libcosim(spec, python=python)
    assert "libcosim: 200 steps" in theirs["stdout"]
    _agree(ours, theirs, [f"{r}.{w}[{i + 1}]" for r, w, i in cols])


def test_with_exact_step_sizes_the_difference_is_rounding(scenario, short):
    cols, spec, _ours = short
    m, _cols, _spec, exact = _both(scenario, T_SHORT, libcosim_steps=False)
    m.close()
    theirs = run_libcosim(spec)
    assert np.any(exact["values"] != theirs["values"])
    err = _agree(exact, theirs, [f"{r}.{w}[{i + 1}]" for r, w, i in cols], rtol=1e-6)
    assert err > 0


def test_the_jacobi_runs_do_not_oscillate_at_the_step_frequency(short):
    """No algebraic loop crosses an FMU boundary (model.md §4.1), so the fixed-step
    Jacobi scheme carries the contact forces smoothly: their step-to-step change is
    a smooth signal, not a sign alternation (the first cut's rail-velocity loop, torn
    by the Jacobi transfer, alternated with a period of 4 steps and 0.1 m/s)."""
    cols, _spec, ours = short
    for row in ("Fy_ws", "Tspin_ws"):
        k = cols.index(("wheelrail", row, 0))
        x = ours["values"][20:, k]
        rms1, rms2 = (float(np.sqrt(np.mean(np.diff(x, n) ** 2))) for n in (1, 2))
        # an oscillation with a period of a few steps has second differences as large as
        # its first differences; a smooth signal's are far smaller, or (a signal that
        # has settled, e.g. the spin torque at pure rolling) both are rounding-sized:
        # below 1e-4 of the signal (the first cut's spin torque swung by 300 N.m of 570)
        assert rms2 < 0.2 * rms1 or rms2 < 1e-4 * float(np.max(np.abs(x))), (row, rms1, rms2)


@pytest.mark.slow
def test_full_run_same_algorithm_and_figures_of_merit(scenario):
    """The whole demo run: libcosim == Jacobi master; both against the rollback run."""
    sc = scenario
    m = jacobi_master(build_system(sc), libcosim_steps=True)
    m.setup()
    cols, every = record_columns(m), output_columns(m)
    spec = libcosim_spec(m, sc.t_end_s, every)  # libcosim records every output
    ours = run_jacobi(m, sc.t_end_s, cols)
    theirs = run_libcosim(spec)
    pick = [every.index(c) for c in cols]
    _agree(ours, {**theirs, "values": theirs["values"][:, pick]},
           [f"{r}.{w}[{i + 1}]" for r, w, i in cols])
    lc = as_result(sc, m, theirs, every).summary
    m.close()
    ref = run_scenario(sc).summary
    keys = [("leading_outer_wheel", k) for k in ("lateral_force_steady_N",
            "lateral_force_peak_N", "work_steady_J_per_m", "work_peak_J_per_m")]
    keys += [(k, None) for k in ("front_truck_work_steady_J_per_m",
                                 "vehicle_work_steady_J_per_m")]
    rel = {}
    for k1, k2 in keys:
        a_, b_ = (lc[k1], ref[k1]) if k2 is None else (lc[k1][k2], ref[k1][k2])
        rel[k2 or k1] = (a_, b_, a_ / b_ - 1.0)
    for k, (a_, b_, r) in rel.items():
        print(f"{k:36s} libcosim {a_:12.5g}  rollback {b_:12.5g}  {100 * r:+7.2f} %")
    worst = max(rel, key=lambda k: abs(rel[k][2]))
    assert abs(rel[worst][2]) <= 0.01, f"{worst}: {rel[worst]}"
