"""Each FMU's defaults describe the demo's operating point (common/operating_point.py).

Checked against the other FMUs' models and against the demo scenario, never against
the constants themselves: the WheelRail's default wheel loads are the Vehicle
model's wheel loads at rest on tangent track (V-20), its speed and spin the
Vehicle's; the Vehicle starts its leading wheelset where the Track's default entry
spiral begins; and every parameter the demo scenario sets equals the FMU's default,
so a host that applies no parameters at all (ecos's plain ``init()``) runs the demo.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railcosim.fmus.common.parameters import defaults
from railcosim.fmus.track.geometry import layout_from_values
from railcosim.fmus.track.parameters import PARAMETERS as TRACK
from railcosim.fmus.vehicle.eom import VehicleInputs, initial_state, wheel_loads
from railcosim.fmus.vehicle.parameters import PARAMETERS as VEHICLE
from railcosim.fmus.vehicle.parameters import vehicle_from_values
from railcosim.fmus.wheelrail.interface import VARIABLES as WHEELRAIL_VARIABLES
from railcosim.fmus.wheelrail.parameters import PARAMETERS as WHEELRAIL
from railcosim.orchestrator.study.parameter_binding import role_values
from railcosim.orchestrator.study.scenario import load_scenario

DEMO = Path(__file__).resolve().parents[2] / "scenarios/paper/conventional_new_aar.toml"
WHEELRAIL_INPUT = {v.name: v.start for v in WHEELRAIL_VARIABLES if v.causality == "input"}


def test_wheelrails_default_wheel_loads_are_the_vehicles_static_loads():
    setup = vehicle_from_values(defaults(VEHICLE))
    x = initial_state(setup.params, setup.speed)
    q_l, q_r = wheel_loads(x, VehicleInputs(V=setup.speed), setup.params)
    np.testing.assert_allclose(q_l, WHEELRAIL_INPUT["Q_L"], rtol=1e-12)
    np.testing.assert_allclose(q_r, WHEELRAIL_INPUT["Q_R"], rtol=1e-12)
    assert WHEELRAIL_INPUT["Q_L"] == pytest.approx(53.27e3, abs=10.0)  # not half of it


def test_wheelrails_default_speed_and_spin_are_the_vehicles():
    setup = vehicle_from_values(defaults(VEHICLE))
    assert WHEELRAIL_INPUT["V"] == setup.speed
    assert WHEELRAIL_INPUT["omega_ws"] == pytest.approx(setup.speed / setup.params.r_o,
                                                         rel=1e-12)


def test_the_vehicle_starts_at_the_tracks_default_curve_entry():
    s0 = vehicle_from_values(defaults(VEHICLE)).s0
    layout = layout_from_values(defaults(TRACK))
    assert s0 == layout.spiral_start
    kappa = layout.geometry(np.array([s0 - 1.0, s0, s0 + 10.0]))["kappa"]
    assert kappa[0] == 0.0 and kappa[1] == 0.0 and kappa[2] > 0.0


def test_every_value_the_demo_sets_is_the_fmus_default():
    sc = load_scenario(DEMO)
    values = role_values(sc)
    tables = {"track": defaults(TRACK), "vehicle": defaults(VEHICLE),
              "wheelrail": defaults(WHEELRAIL)}
    for role, params in values.items():
        for name, value in params.items():
            if role == "track" and name in ("curve_radius", "curve_degrees"):
                continue  # the demo gives the radius, the default the degrees: below
            expected = tables[role][name]
            if isinstance(expected, str):
                assert value == expected, (role, name)
            else:
                assert value == pytest.approx(expected, rel=1e-12), (role, name)
    demo = layout_from_values({**tables["track"], **values["track"]})
    default = layout_from_values(tables["track"])
    assert demo.radius == pytest.approx(default.radius, rel=1e-12)
