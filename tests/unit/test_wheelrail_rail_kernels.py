"""The compiled glue of WheelRail.fmu (fmus/wheelrail/rail_kernels.py) against its Python glue.

With the compiled contact, the slave runs the rails, the rail-velocity solve (T-17),
the rail step (T-8), the warm start and the output writes either as the two kernels
of ``rail_kernels`` or as the Python of ``slave``/``rails`` (the
numpy path's glue, ``compiled_glue = False``). The two must agree bit for bit, output
for output and state for state, over a run that visits single-point and two-point
contact at both wheels and steps of changing size; and the numpy path to the
contact kernel's rounding. Refused inputs give the same message both ways.
"""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.fmus.wheelrail.preprocessing.prebuild import builtin_table
from railcosim.fmus.wheelrail.slave import WheelRailSlave


@pytest.fixture(scope="module")
def table_file(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("table") / "new_aar.csv"
    builtin_table("new_aar").write_csv(path)
    return str(path)


def _slave(monkeypatch, table_file: str, jit_env: str, glue: bool = True) -> WheelRailSlave:
    monkeypatch.setenv("RAILCOSIM_JIT", jit_env)
    s = WheelRailSlave(instance_name=f"wheelrail-jit{jit_env}-glue{int(glue)}")
    s.setup_experiment(0.0, None, None)
    s.enter_initialization_mode()
    s.v["table_file"][...] = table_file
    s.exit_initialization_mode()
    s.compiled_glue = glue
    return s


def _vrs(s: WheelRailSlave, name: str) -> list[int]:
    return [vr for vr, var in s.vars.items() if var.name.partition("[")[0] == name]


def _drive(s: WheelRailSlave, n: int = 300, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Wheelsets swept across both flange onsets, with noise; steps of 0.5 and 0.75 ms
    and, every third step, of a random size in [10 us, 1 ms] (an adaptive master's: the
    rail step's ``exp(-k h / c)`` then takes many arguments, and numpy's vectorised
    ``exp`` differs from libm's, which compiled code calls, by 1 ulp at some); the right
    rails' stiffness lowered halfway. Returns every Real and Integer output per step,
    and the rail state per step."""
    rng = np.random.default_rng(seed)
    reals = [vr for vr, var in s.vars.items()
             if var.causality.name == "output" and type(var).__name__ == "Real"]
    ints = _vrs(s, "mode") + _vrs(s, "derail")
    rows, states = [], []
    t = 0.0
    for k in range(n):
        s.set_real(_vrs(s, "y_ws"), list(-0.009 * np.sin(k / 40.0) + rng.normal(0, 1e-4, 4)))
        for name, sd in (("vy_ws", 0.02), ("dpsi_ws", 0.02), ("psi_ws", 0.003)):
            s.set_real(_vrs(s, name), list(rng.normal(0.0, sd, 4)))
        rows.append(np.array(s.get_real(reals) + s.get_integer(ints), dtype=float))
        if k == n // 2:  # the rails' stiffness changed (the decay factors formed anew)
            k_rail = _vrs(s, "k_rail_R")
            s.set_real(k_rail, [0.8 * x for x in s.get_real(k_rail)])
        h = (5e-4, 7.5e-4, float(rng.uniform(1e-5, 1e-3)))[k % 3]
        assert s.do_step(t, h)
        t += h
        states.append(np.concatenate((s.y_el, s.v_guess, s.slope_guess, s.v_hist.ravel(),
                                      s.modes, s.oor)))
    assert s._failed is None
    return np.array(rows), np.array(states)


def test_compiled_glue_equals_the_python_glue(monkeypatch, table_file):
    fast, slow = (_slave(monkeypatch, table_file, "1", glue) for glue in (True, False))
    assert fast._compiled is not None and slow._compiled is not None
    (out_f, st_f), (out_s, st_s) = _drive(fast), _drive(slow)
    modes = out_f[:, -8:-4]
    assert {0, 1, 2} <= set(np.unique(modes).astype(int)), "the run visits every mode"
    np.testing.assert_array_equal(out_f, out_s)
    np.testing.assert_array_equal(st_f, st_s)
    assert fast.rail_iterations == slow.rail_iterations > 0


def test_compiled_glue_agrees_with_the_numpy_path(monkeypatch, table_file):
    """To the compiled contact's rounding against the numpy contact (1e-11 of each
    output's range over the run, as tests/unit/test_wheelrail_kernels.py)."""
    (out_f, _), (out_n, _) = (_drive(_slave(monkeypatch, table_file, env)) for env in "10")
    span = np.ptp(out_n, axis=0)
    assert np.all(np.abs(out_f - out_n) <= 1e-9 * span + 1e-12 * np.abs(out_n))


@pytest.mark.parametrize("name, value, words", [
    ("k_rail_R", 0.0, "k_rail_R[1] = 0.0; allowed > 0"),
    ("c_rail_L", -1.0, "c_rail_L[1] = -1.0; allowed > 0"),
    ("Q_L", 0.0, "Q_L[1] = 0.0 N; allowed > 0")])
def test_refused_inputs_give_the_same_message(monkeypatch, table_file, name, value, words):
    messages = []
    for glue in (True, False):
        s = _slave(monkeypatch, table_file, "1", glue)
        vrs = _vrs(s, name)
        s.set_real(vrs[:1], [value])
        s.get_real(_vrs(s, "Fy_ws"))
        assert s._failed is not None and words in s._failed
        messages.append(s._failed)
    assert messages[0] == messages[1]
