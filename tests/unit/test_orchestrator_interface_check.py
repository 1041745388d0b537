"""Role interfaces derived from the wiring, and the check naming every problem."""

from __future__ import annotations

import pytest

from railcosim.orchestrator.cosim.connections import DEFAULT_CONNECTIONS
from railcosim.orchestrator.cosim.fmu_instance import Row
from railcosim.orchestrator.cosim.interface_check import (
    check_interface,
    interface_table,
    role_interface,
)
from railcosim.orchestrator.errors import InterfaceError


def rows_for(required):
    return {r.name: Row(r.name, r.type, r.causality, r.unit, tuple(range(r.size)), r.size > 1)
            for r in required}


def test_interfaces_come_from_the_connections():
    wr = {(r.name, r.causality): r for r in role_interface("wheelrail")}
    assert ("mode", "output") in wr and wr[("mode", "output")].type == "Integer"
    assert wr[("kappa_ws", "input")].unit == "1/m" and wr[("kappa_ws", "input")].size == 4
    assert wr[("Fy_ws", "output")].unit == "N"
    assert wr[("k_rail_L", "input")].unit == "N/m"
    assert not {n for n, _ in wr} & {"y_rail_L", "v_rail_L", "F_rail_L"}  # WheelRail's own
    tr = {(r.name, r.causality): r for r in role_interface("track")}
    assert tr[("kappa", "output")].size == 7  # feeds the vehicle's 7 stations
    assert tr[("s_station", "input")].unit == "m"
    ve = {(r.name, r.causality) for r in role_interface("vehicle")}
    assert {("y_ws", "output"), ("psi_ws", "output"), ("Fy_ws", "input")} <= ve
    required = {(c.target, c.input) for c in DEFAULT_CONNECTIONS if not c.optional}
    for role, name in required:
        assert (name, "input") in {(r.name, r.causality) for r in role_interface(role)}
    # optional connections are required only when the master makes them
    optional = {(c.target, c.input) for c in DEFAULT_CONNECTIONS if c.optional}
    assert optional
    for role, name in optional:
        assert (name, "input") not in {(r.name, r.causality) for r in role_interface(role)}
        assert (name, "input") in {(r.name, r.causality)
                                   for r in role_interface(role, include_optional=True)}


def test_a_conforming_fmu_passes():
    req = role_interface("track")
    check_interface("track", "T.fmu", rows_for(req), req)


def test_every_mismatch_is_named():
    req = role_interface("wheelrail")
    rows = rows_for(req)
    del rows["mode"]
    rows["Fy_ws"] = Row("Fy_ws", "Real", "output", "kN", (0, 1, 2, 3), True)
    rows["y_ws"] = Row("y_ws", "Real", "output", "m", (0, 1, 2, 3), True)
    rows["kappa_ws"] = Row("kappa_ws", "Real", "input", "1/m", (0, 1), True)
    rows["Q_L"] = Row("Q_L", "Integer", "input", None, (0, 1, 2, 3), True)
    with pytest.raises(InterfaceError) as info:
        check_interface("wheelrail", "W.fmu", rows, req)
    msg = str(info.value)
    assert "(5 problem(s))" in msg
    assert "variable 'mode' missing; required: output Integer of size >= 4" in msg
    assert "'Fy_ws': unit 'kN', required 'N'" in msg
    assert "'y_ws': causality 'output', required 'input'" in msg
    assert "'kappa_ws': 2 element(s), required >= 4" in msg
    assert "'Q_L': type Integer, required Real" in msg


def test_interface_table_lists_every_role():
    table = interface_table()
    for role in ("track", "wheelrail", "vehicle"):
        assert f"| {role} |" in table
