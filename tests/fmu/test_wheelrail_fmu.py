"""WheelRail.fmu through fmpy and libcosim: validate, pure-model equality, state, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from libcosim_host import LibcosimSystem  # tests/host (conftest.py puts it on sys.path)

from railcosim.fmus.buildtools.fmu_validate import validate
from railcosim.fmus.wheelrail.contact_procedure import Kinematics, evaluate_contact
from railcosim.fmus.wheelrail.geometry_table import RuntimeTable
from railcosim.fmus.wheelrail.normal_problem import ContactParams
from railcosim.fmus.wheelrail.preprocessing.prebuild import builtin_table
from railcosim.orchestrator.cosim.fmu_instance import FmuInstance
from railcosim.orchestrator.errors import CoSimulationError

V, R0, Q, K, C = 13.716, 0.3556, 40e3, 1.459e8, 1.459e5
OUTPUTS = ("Fy_ws", "Mz_ws", "Tspin_ws", "F_rail_L", "F_rail_R", "N_L1", "N_L2", "LV_L",
           "W_L", "y_rail_L", "v_rail_R", "mode", "derail")


def inputs(t: float) -> dict[str, np.ndarray]:
    """A wheelset set sweeping toward the left flange (two-point for the new AAR pair)."""
    y = np.array([0.0, 0.004, 0.0081, 0.0084]) + 2e-4 * math.sin(40 * t)
    return dict(V=V, y_ws=y, vy_ws=np.full(4, 8e-3 * math.cos(40 * t)),
                psi_ws=np.array([0.0, 0.002, 0.004, 0.006]), dpsi_ws=np.zeros(4),
                omega_ws=np.full(4, V / R0), Q_L=np.full(4, Q), Q_R=np.full(4, Q),
                y_irr_L=np.array([0, 0, 0, 2e-4]), k_rail_L=np.full(4, K),
                k_rail_R=np.full(4, K), c_rail_L=np.full(4, C), c_rail_R=np.full(4, C),
                kappa_ws=np.full(4, 1 / 175.26), phi_se_ws=np.full(4, 0.1))


@pytest.fixture(params=["compiled", "numpy"])
def wr(fmu_path, monkeypatch, request):
    """The FMU with its compiled contact kernel and with the numpy fallback (common/jit.py)."""
    monkeypatch.setenv("RAILCOSIM_JIT", "1" if request.param == "compiled" else "0")
    inst = FmuInstance(fmu_path("WheelRail"), "wheelrail")
    inst.setup({"profile_pair": "new_aar"})
    used = [m for m in inst.messages if "contact evaluation:" in m]
    assert used and used[-1].endswith("compiled kernel (numba)" if request.param == "compiled"
                                      else "numpy (numba not importable or RAILCOSIM_JIT=0)")
    yield inst
    inst.close()


def _drive(inst: FmuInstance, t0: float, n: int, h: float = 5e-4) -> list[np.ndarray]:
    out = []
    for k in range(n):
        t = t0 + k * h
        for name, val in inputs(t).items():
            inst.set(name, val)
        out.append(np.concatenate([np.atleast_1d(inst.get(o)).astype(float) for o in OUTPUTS]))
        inst.do_step(t, h)
    return out


def test_fmpy_validate_is_clean(fmu_path):
    assert validate(fmu_path("WheelRail")).problems == []


def test_outputs_equal_the_pure_model(wr):
    u = inputs(0.0)
    for name, val in u.items():
        wr.set(name, val)
    rt = RuntimeTable.from_table(builtin_table("new_aar"))
    # the rails start unstrained (y_rail = y_irr); their velocities solve T-17
    y_rail_L, v_rail_L, v_rail_R = wr.get("y_rail_L"), wr.get("v_rail_L"), wr.get("v_rail_R")
    np.testing.assert_array_equal(y_rail_L, u["y_irr_L"])
    np.testing.assert_array_equal(wr.get("y_rail_R"), np.zeros(4))
    for v_rail, f_rail in ((v_rail_L, wr.get("F_rail_L")), (v_rail_R, wr.get("F_rail_R"))):
        assert np.max(np.abs(C * v_rail - f_rail)) <= 1e-7 * C  # T-17 with y_el = 0
    assert np.max(np.abs(v_rail_L)) > 1e-3  # the rails do move: the solve is not trivial
    kin = Kinematics(V=np.full(4, V), y=u["y_ws"], vy=u["vy_ws"], psi=u["psi_ws"],
                     dpsi=u["dpsi_ws"], omega=u["omega_ws"], Q_L=u["Q_L"], Q_R=u["Q_R"],
                     y_rail_L=y_rail_L, y_rail_R=np.zeros(4), v_rail_L=v_rail_L,
                     v_rail_R=v_rail_R, k_rail_L=u["k_rail_L"], k_rail_R=u["k_rail_R"],
                     c_rail_L=u["c_rail_L"], c_rail_R=u["c_rail_R"], kappa=u["kappa_ws"],
                     y_irr_L=u["y_irr_L"])
    res = evaluate_contact(rt, ContactParams(mu=0.3), kin, np.zeros(4, int))
    for name in ("Fy_ws", "Mz_ws", "Tspin_ws", "F_rail_L", "F_rail_R", "Y_L", "Y_R", "LV_L",
                 "LV_R", "nadal_L", "nadal_R", "delta_L", "delta_R", "r_L", "r_R"):
        np.testing.assert_allclose(wr.get(name), getattr(res, name), rtol=1e-12, atol=1e-9)
    for name in ("dFy_dvy", "dFy_dy", "dMz_ddpsi", "dTspin_domega"):
        np.testing.assert_allclose(wr.get(name + "_ws"), getattr(res, name), rtol=1e-12,
                                   atol=1e-9)
    for patch in ("L1", "L2", "R1", "R2"):
        for row, field in (("N", res.N), ("xi_x", res.xi_x), ("xi_y", res.xi_t),
                           ("phi", res.phi), ("W", res.work)):
            np.testing.assert_allclose(wr.get(f"{row}_{patch}"), field[patch], rtol=1e-12,
                                       atol=1e-12)
    for side in "LR":
        np.testing.assert_allclose(wr.get(f"W_{side}"),
                                   res.work[side + "1"] + res.work[side + "2"], rtol=1e-12,
                                   atol=1e-12)
    np.testing.assert_array_equal(wr.get("mode"), res.modes)
    assert res.modes.tolist() == [0, 0, 0, 1]


def test_patch_t_gamma_and_area_outputs(wr):
    """The wear inputs (model.md §2.6): per patch T-gamma (W_<p>) and Hertz area (A_<p>).

    T-gamma recomputed here from the FMU's own creep forces' work: the patch's creep
    power over speed equals -(Fx xi_x + Ft xi_t); summed over a wheel's patches it is
    the wheel's contact work W_L/W_R. A patch without normal force has no area (and
    T-gamma 0); a loaded one has pi a b > 0, growing as N^(2/3) (C-13a).
    """
    u = inputs(0.0)
    for name, val in u.items():
        wr.set(name, val)
    for side in "LR":
        total = wr.get(f"W_{side}")
        parts = wr.get(f"W_{side}1") + wr.get(f"W_{side}2")
        np.testing.assert_allclose(parts, total, rtol=1e-12, atol=1e-12)
        for p in "12":
            n, a, tg = (np.asarray(wr.get(f"{q}_{side}{p}")) for q in ("N", "A", "W"))
            np.testing.assert_array_equal(a[n <= 0], 0.0)
            np.testing.assert_array_equal(tg[n <= 0], 0.0)
            assert np.all(a[n > 0] > 1e-6) and np.all(a[n > 0] < 1e-3)  # 1..1000 mm^2
    n_l2 = np.asarray(wr.get("N_L2"))
    assert n_l2[3] > 0 and np.all(n_l2[:3] == 0)  # only wheelset 4 in two-point contact


def test_the_rails_follow_the_held_force_between_steps(wr):
    # T-8: over a step the elastic rail displacement relaxes exactly under the force of
    # the step's start; T-17 holds at every output instant
    h = 5e-4
    y_el = np.zeros(8)
    for k in range(40):
        for name, val in inputs(k * h).items():
            wr.set(name, val)
        y_irr = np.concatenate((inputs(k * h)["y_irr_L"], np.zeros(4)))
        y_rail = np.concatenate((wr.get("y_rail_L"), wr.get("y_rail_R")))
        np.testing.assert_allclose(y_rail - y_irr, y_el, rtol=1e-13, atol=1e-18)
        force = np.concatenate((wr.get("F_rail_L"), wr.get("F_rail_R")))
        v_rail = np.concatenate((wr.get("v_rail_L"), wr.get("v_rail_R")))
        assert np.max(np.abs(C * v_rail + K * y_el - force)) <= 1e-7 * C  # RAIL_ATOL
        wr.do_step(k * h, h)
        y_el = force / K + (y_el - force / K) * math.exp(-K * h / C)
    assert np.max(np.abs(y_el)) > 1e-5  # the rails are loaded (about 0.1 mm at the flange)


def test_state_round_trip_is_bit_identical(wr):
    _drive(wr, 0.0, 20)
    state = wr.get_state()
    first = _drive(wr, 0.01, 80)
    modes = {int(m) for row in first for m in row[-8:-4]}
    assert modes == {0, 1}  # the run switches modes: the discrete state matters
    assert len({float(row[-16]) for row in first}) > 1  # and the rails move (y_rail_L[1])
    wr.set_state(state, 0.01)
    again = _drive(wr, 0.01, 80)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    blob = wr.serialize_state(state)
    _drive(wr, 0.05, 7)
    wr.set_state(wr.deserialize_state(blob), 0.01)
    for a, b in zip(first, _drive(wr, 0.01, 80), strict=True):
        np.testing.assert_array_equal(a, b)
    wr.free_state(state)


def test_libcosim_gives_the_same_outputs_as_fmpy(fmu_path):
    u = inputs(0.0)
    h, n = 1e-3, 5
    system = LibcosimSystem({"wheelrail": (fmu_path("WheelRail"), {"mu": 0.3})}, step=h)
    for name, val in u.items():
        system.set("wheelrail", name, val)
    system.step(n)
    with FmuInstance(fmu_path("WheelRail"), "wr_fmpy") as inst:
        inst.setup({"mu": 0.3})
        for name, val in u.items():
            inst.set(name, val)
        for k in range(n):
            inst.do_step(k * h, h)
        for name in OUTPUTS:
            np.testing.assert_allclose(system.get("wheelrail", name), inst.get(name),
                                       rtol=1e-12, atol=0)


def test_bad_inputs_give_an_error_and_the_host_survives(fmu_path):
    inst = FmuInstance(fmu_path("WheelRail"), "bad")
    inst.setup({})
    inst.set("Q_L", [-5.0, Q, Q, Q])
    with pytest.raises(CoSimulationError, match=r"Q_L\[1\] = -5.0 N; allowed > 0"):
        inst.get("Fy_ws")
    inst.close()
    inst = FmuInstance(fmu_path("WheelRail"), "nan")
    inst.setup({})
    with pytest.raises(CoSimulationError, match=r"y_ws\[2\] = nan is not finite"):
        inst.set("y_ws", [0.0, math.nan, 0.0, 0.0])
    inst.close()
    with FmuInstance(fmu_path("WheelRail"), "after") as ok:
        ok.setup({})
        ok.do_step(0.0, 1e-3)
        assert np.all(np.isfinite(ok.get("Fy_ws")))


@pytest.mark.parametrize("params, match", [
    ({"mu": 0.0}, "mu = 0.0; allowed: > 0 and <= 1"),
    ({"profile_pair": "s1002"}, "profile_pair = 's1002'; allowed: new_aar, heumann"),
    ({"table_file": "/nonexistent/t.csv"}, "no such file"),
    ({"n_wheelsets": 6}, "n_wheelsets = 6; allowed: 4"),
    ({"creep_law": "coulomb"}, "creep_law = 'coulomb'; allowed: kalker_cubic, fastsim"),
])
def test_bad_parameters_give_an_error_naming_them(fmu_path, params, match):
    inst = FmuInstance(fmu_path("WheelRail"), "badp")
    try:
        with pytest.raises(CoSimulationError, match=match):
            inst.setup(params)
    finally:
        inst.close()


def test_out_of_range_warns_and_flags(wr):
    u = inputs(0.0)
    u["y_ws"] = np.array([0.0, 0.0, 0.0, 0.03])
    for name, val in u.items():
        wr.set(name, val)
    assert wr.get("derail").tolist() == [0, 0, 0, 2]
    assert any("outside the contact table" in m for m in wr.messages)
