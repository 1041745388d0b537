"""Vehicle.fmu through fmpy and through libcosim (a second, independent master)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from libcosim_host import LibcosimSystem  # tests/host (conftest.py puts it on sys.path)

from railcosim.fmus.buildtools.fmu_validate import validate
from railcosim.fmus.common import jit
from railcosim.fmus.vehicle.eom import VehicleInputs, initial_state
from railcosim.fmus.vehicle.integrator import rk4_advance
from railcosim.fmus.vehicle.parameter_set import load_design
from railcosim.orchestrator.cosim.fmu_instance import FmuInstance
from railcosim.orchestrator.errors import CoSimulationError

V = 13.716
LBF, FT = 4.4482216152605, 0.3048
PARAMS = {"truck_design": "forced_steered", "profile": "new_aar", "speed": V, "s0": 10.0,
          "h_sub": 1.0e-4}
H = 5e-4


@pytest.fixture
def vehicle(fmu_path):
    inst = FmuInstance(fmu_path("Vehicle"), "vehicle")
    inst.setup(PARAMS)
    yield inst
    inst.close()


def test_fmpy_validate_is_clean(fmu_path):
    assert validate(fmu_path("Vehicle")).problems == []


def _forcing(t: float) -> dict[str, np.ndarray]:
    return {"Fy_ws": 2e4 * math.sin(40 * t) * np.array([1.0, -0.5, 0.3, 0.2]),
            "Mz_ws": 3e3 * math.cos(25 * t) * np.ones(4),
            "Tspin_ws": -500.0 * np.ones(4),
            "kappa": np.full(7, 1e-3 * t), "dkappa_ds": np.full(7, 1e-4),
            "phi_se": np.full(7, 1e-3 * t), "dphi_se_ds": np.full(7, 5e-5)}


def test_static_outputs_and_station_positions(vehicle):
    p = load_design("forced_steered", "new_aar")
    share = (4854.0 + 4697.0 / 2 + 70190.0 / 4) / 2 * LBF
    np.testing.assert_allclose(vehicle.get("Q_L"), share, rtol=1e-12)
    np.testing.assert_allclose(vehicle.get("Q_R"), share, rtol=1e-12)
    s = vehicle.get("s_station")
    b, ls = p.b, p.l_s
    np.testing.assert_allclose(s, 10.0 - np.array([0, 2 * b, 2 * ls, 2 * ls + 2 * b, b,
                                                   b + 2 * ls, b + ls]), rtol=1e-15)
    np.testing.assert_allclose(vehicle.get("omega_ws"), V / p.r_o)
    assert vehicle.get("V") == V
    for n in range(4):
        vehicle.do_step(n * H, H)
    np.testing.assert_allclose(vehicle.get("s_station")[0], 10.0 + V * 4 * H, rtol=1e-14)


@pytest.mark.parametrize("jit_env", ["0", "1"])
def test_outputs_equal_the_pure_model(fmu_path, monkeypatch, jit_env):
    """The numpy path (RAILCOSIM_JIT=0) is the pure model bit for bit; the compiled
    kernels (kernels.py, the default with numba) equal it to rounding."""
    monkeypatch.setenv("RAILCOSIM_JIT", jit_env)  # read by the FMU at configuration
    p = load_design("forced_steered", "new_aar")
    x = initial_state(p, V)
    T = 420 * LBF * FT
    j_spin = np.full(4, -2 * 2.0e7 * p.r_o**2 / V)  # default creep_f11_estimate (V-19b)
    with FmuInstance(fmu_path("Vehicle"), "vehicle") as vehicle:
        vehicle.setup(PARAMS)
        for n in range(40):
            t = n * H
            f = _forcing(t)
            for k, val in f.items():
                vehicle.set(k, val)
            vehicle.do_step(t, H)
            u = VehicleInputs(V=V, T_drive=T, Fy=f["Fy_ws"], Mz=f["Mz_ws"],
                              Tspin=f["Tspin_ws"], kappa=f["kappa"], dkappa_ds=f["dkappa_ds"],
                              phi_se=f["phi_se"], dphi_se_ds=f["dphi_se_ds"],
                              dTspin_domega=j_spin, omega_ref=x[30:34].copy())
            x = rk4_advance(x, t, H, 1e-4, u, p)
        got = {k: vehicle.get(k) for k in ("y_ws", "dpsi_T", "phi_c", "omega_ws")}
    for k, ref in (("y_ws", x[0:4]), ("dpsi_T", x[25:27]), ("phi_c", x[14]),
                   ("omega_ws", x[30:34])):
        if jit_env == "0" or not jit.AVAILABLE:
            np.testing.assert_array_equal(got[k], ref)
        else:
            np.testing.assert_allclose(got[k], ref, rtol=1e-12,
                                       atol=1e-12 * np.max(np.abs(ref)))


def _drive(inst: FmuInstance, t0: float, n: int) -> list[np.ndarray]:
    out = []
    for k in range(n):
        t = t0 + k * H
        for name, val in _forcing(t).items():
            inst.set(name, val)
        inst.do_step(t, H)
        out.append(np.concatenate([np.atleast_1d(inst.get(k)) for k in
                                   ("y_ws", "psi_ws", "omega_ws", "Q_L", "F_sy", "M_fz",
                                    "gamma_b", "phi_c", "s_station")]))
    return out


def test_state_round_trip_is_bit_identical(vehicle):
    _drive(vehicle, 0.0, 20)
    state = vehicle.get_state()
    first = _drive(vehicle, 20 * H, 60)
    vehicle.set_state(state, 20 * H)
    again = _drive(vehicle, 20 * H, 60)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    blob = vehicle.serialize_state(state)
    _drive(vehicle, 80 * H, 10)
    vehicle.set_state(vehicle.deserialize_state(blob), 20 * H)
    again2 = _drive(vehicle, 20 * H, 60)
    for a, b in zip(first, again2, strict=True):
        np.testing.assert_array_equal(a, b)
    vehicle.free_state(state)


@pytest.mark.parametrize("name, value, match", [
    ("Fy_ws", [0.0, math.nan, 0.0, 0.0], r"Fy_ws\[2\] = nan is not finite"),
    ("kappa", [0.0] * 6 + [math.inf], r"kappa\[7\] = inf is not finite"),
])
def test_nan_input_gives_an_error_status_and_the_host_survives(fmu_path, name, value, match):
    with FmuInstance(fmu_path("Vehicle"), "nan") as inst:
        inst.setup(PARAMS)
        with pytest.raises(CoSimulationError, match=match):
            inst.set(name, value)
    # the host process goes on: a new instance works
    with FmuInstance(fmu_path("Vehicle"), "after") as inst:
        inst.setup(PARAMS)
        inst.do_step(0.0, H)
        assert np.all(np.isfinite(inst.get("y_ws")))


def test_diverging_integration_gives_an_error_naming_time_and_state(fmu_path):
    with FmuInstance(fmu_path("Vehicle"), "diverge") as inst:
        inst.setup(PARAMS)
        inst.set("Fy_ws", [5e7, 0.0, 0.0, 0.0])
        with pytest.raises(CoSimulationError, match=r"diverged at t = 0\.\d+ s: v?y_ws\[1\]"):
            for n in range(200):
                inst.do_step(n * H, H)


@pytest.mark.parametrize("params, match", [
    ({"truck_design": "hover"}, "truck_design = 'hover'; allowed: conventional, "
     "self_steered, forced_steered"),
    ({"profile": "s1002"}, "profile = 's1002'; allowed: new_aar, heumann"),
    ({"speed": -1.0}, r"speed = -1.0 m/s; allowed: > 0"),
    ({"h_sub": 5e-4}, r"h_sub = 0.0005 s; allowed: > 0 and <= 0.000348"),
    ({"overrides": "k_pxx = 1 lb/ft"}, "override: unknown key 'k_pxx'"),
    ({"overrides": "k_py = -3 lb/ft"}, r"override: k_py = -3.0 lb/ft; allowed: > 0.0"),
    ({"overrides": "G = 0.3 -"}, r"G = 0.3; allowed: within 1% of the kinematic gain"),
    ({"param_file": "/nonexistent/v.toml"}, "parameter file not found"),
])
def test_bad_parameters_give_an_error_naming_them(fmu_path, params, match):
    inst = FmuInstance(fmu_path("Vehicle"), "bad")
    try:
        with pytest.raises(CoSimulationError, match=match):
            inst.setup({**PARAMS, **params})
    finally:
        inst.close()


def _closed_loop(inst: FmuInstance, n: int, f11: float = 1.0e7) -> np.ndarray:
    """Drive the FMU with a held linear creep torque computed from its outputs."""
    p = load_design("forced_steered", "new_aar")
    for k in range(n):
        om = inst.get("omega_ws")
        inst.set("Tspin_ws", -2 * f11 * p.r_o**2 * (om - V / p.r_o) / V)
        inst.do_step(k * H, H)
    return inst.get("omega_ws") - V / p.r_o


def test_spin_creep_is_stable_with_the_default_estimate_and_not_without(fmu_path):
    p = load_design("forced_steered", "new_aar")
    T = 420 * LBF * FT
    with FmuInstance(fmu_path("Vehicle"), "spin") as inst:
        inst.setup(PARAMS)
        dev = _closed_loop(inst, 400)
        # steady: creep torque balances the drive torque
        np.testing.assert_allclose(dev, T * V / (2 * 1.0e7 * p.r_o**2), rtol=1e-3)
    with FmuInstance(fmu_path("Vehicle"), "spin_held") as inst:
        inst.setup({**PARAMS, "creep_f11_estimate": 0.0})
        with pytest.raises(CoSimulationError, match=r"diverged .* omega_ws"):
            _closed_loop(inst, 400)


def test_gain_override_is_accepted_when_explicit(fmu_path):
    with FmuInstance(fmu_path("Vehicle"), "gain") as inst:
        inst.setup({**PARAMS, "overrides": "G = 0.12 -", "allow_gain_override": True})
        inst.do_step(0.0, H)


def test_libcosim_gives_the_same_outputs_as_fmpy(fmu_path):
    f = _forcing(0.01)
    n = 20
    system = LibcosimSystem({"vehicle": (fmu_path("Vehicle"), PARAMS)}, step=H)
    for k, val in f.items():
        system.set("vehicle", k, val)
    system.step(n)
    with FmuInstance(fmu_path("Vehicle"), "vehicle_fmpy") as inst:
        inst.setup(PARAMS)
        for k, val in f.items():
            inst.set(k, val)
        for k in range(n):
            inst.do_step(k * H, H)
        for name in ("y_ws", "psi_ws", "omega_ws", "Q_L", "Q_R", "y_c", "phi_c", "F_py",
                     "M_fz", "gamma_b", "s_station"):
            np.testing.assert_allclose(system.get("vehicle", name), inst.get(name),
                                       rtol=1e-12, atol=0)
