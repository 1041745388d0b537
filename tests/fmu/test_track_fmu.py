"""Track.fmu through fmpy and through libcosim (a second, independent master)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from libcosim_host import LibcosimSystem  # tests/host (conftest.py puts it on sys.path)

from railcosim.fmus.buildtools.fmu_validate import validate
from railcosim.fmus.track.geometry import TrackLayout, radius_from_degrees
from railcosim.orchestrator.cosim.fmu_instance import FmuInstance
from railcosim.orchestrator.errors import CoSimulationError

PARAMS = {"spiral_length": 45.72, "curve_degrees": 10.0, "tangent_length": 20.0,
          "k_rail": 1.459e8, "c_rail": 1.459e5}
STATIONS = np.array([40.0, 38.0, 25.0, 23.0, 39.0, 24.0, 31.5])


@pytest.fixture
def track(fmu_path):
    inst = FmuInstance(fmu_path("Track"), "track")
    inst.setup(PARAMS)
    yield inst
    inst.close()


def test_fmpy_validate_is_clean(fmu_path):
    verdict = validate(fmu_path("Track"))
    assert verdict.problems == []


def test_outputs_equal_the_pure_model(track):
    track.set("s_station", STATIONS)
    layout = TrackLayout(tangent_length=20.0, spiral_length=45.72,
                         radius=radius_from_degrees(10.0), curve_length=200.0)
    expected = layout.geometry(STATIONS)
    for key, value in expected.items():
        np.testing.assert_array_equal(track.get(key), value)
    # the rail properties under every wheel (the rails' dynamics are WheelRail's)
    for name, value in (("k_rail_L", 1.459e8), ("k_rail_R", 1.459e8), ("c_rail_L", 1.459e5),
                        ("c_rail_R", 1.459e5)):
        np.testing.assert_array_equal(track.get(name), np.full(4, value))
    assert not {"F_rail_L", "y_rail_L", "v_rail_L"} & set(track.rows)


def _drive(inst: FmuInstance, t0: float, n: int) -> list[np.ndarray]:
    out = []
    for k in range(n):
        t = t0 + k * 5e-4
        inst.set("s_station", STATIONS + 13.0 * t + 1e-3 * math.sin(50 * t))
        inst.do_step(t, 5e-4)
        out.append(np.concatenate([inst.get(k) for k in
                                   ("kappa", "dkappa_ds", "phi_se", "k_rail_L", "c_rail_R")]))
    return out


def test_state_round_trip_is_bit_identical(track):
    _drive(track, 0.0, 20)
    state = track.get_state()
    first = _drive(track, 0.01, 100)
    track.set_state(state, 0.01)
    again = _drive(track, 0.01, 100)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    # serialised state, restored into the same instance after more steps
    blob = track.serialize_state(state)
    _drive(track, 0.06, 10)
    track.set_state(track.deserialize_state(blob), 0.01)
    again2 = _drive(track, 0.01, 100)
    for a, b in zip(first, again2, strict=True):
        np.testing.assert_array_equal(a, b)
    track.free_state(state)


def test_nan_input_gives_an_error_and_the_host_survives(fmu_path):
    inst = FmuInstance(fmu_path("Track"), "nan")
    inst.setup(PARAMS)
    inst.set("s_station", STATIONS)
    with pytest.raises(CoSimulationError, match=r"s_station\[1\] = inf is not finite"):
        inst.set("s_station", [math.inf] + [0.0] * 6)
    # the bad value was not stored, and the FMU refuses to step on (fmi2Error from
    # the railcosim runtime, fmi2Discard from pythonfmu's stock binary)
    inst.failed = False  # pretend a master that ignores the logged error
    np.testing.assert_array_equal(inst.get("s_station"), STATIONS)
    with pytest.raises(CoSimulationError, match=r"(error|discard).*refusing to step"):
        inst.do_step(0.0, 1e-3)
    inst.close()
    # the process is alive and a new instance works
    with FmuInstance(fmu_path("Track"), "after") as inst:
        inst.setup(PARAMS)
        inst.do_step(0.0, 1e-3)
        assert np.all(np.isfinite(inst.get("kappa")))


@pytest.mark.parametrize("params, match", [
    ({"spiral_length": -3.0}, "spiral_length = -3.0 m; allowed: > 0"),
    ({"curve_degrees": 10.0, "curve_radius": 100.0}, "exactly one of them > 0"),
    ({"hand": "sideways"}, "hand = 'sideways'"),
    ({"c_rail": 0.0}, "c_rail = 0.0"),
    ({"n_wheelsets": 6}, "n_wheelsets = 6; allowed: 4"),
])
def test_bad_parameters_give_an_error_naming_them(fmu_path, params, match):
    inst = FmuInstance(fmu_path("Track"), "bad")
    try:
        with pytest.raises(CoSimulationError, match=match):
            inst.setup(params)
    finally:
        inst.close()


def test_libcosim_gives_the_same_outputs_as_fmpy(fmu_path):
    h, n = 1e-3, 25
    system = LibcosimSystem({"track": (fmu_path("Track"), PARAMS)}, step=h)
    system.set("track", "s_station", STATIONS)
    system.step(n)
    with FmuInstance(fmu_path("Track"), "track_fmpy") as inst:
        inst.setup(PARAMS)
        inst.set("s_station", STATIONS)
        for k in range(n):
            inst.do_step(k * h, h)
        for name in ("kappa", "dkappa_ds", "phi_se", "dphi_se_ds", "k_rail_L", "c_rail_R"):
            np.testing.assert_allclose(system.get("track", name), inst.get(name),
                                       rtol=1e-12, atol=0)
