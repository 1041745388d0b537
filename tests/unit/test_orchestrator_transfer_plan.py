"""Transfer order from connections and declared direct feedthrough (no FMU needed);
the algebraic-loop check of a wiring."""

from __future__ import annotations

import pytest

from railcosim.orchestrator.cosim.connections import DEFAULT_CONNECTIONS, Connection
from railcosim.orchestrator.cosim.transfer_plan import (
    Copy,
    Read,
    Write,
    algebraic_loops,
    final_rows,
    jacobi_plan,
    transfer_plan,
    widen_reads,
)
from railcosim.orchestrator.errors import InterfaceError

ROLES = ("vehicle", "track", "wheelrail")
WR_INPUTS = {c.input for c in DEFAULT_CONNECTIONS if c.target == "wheelrail"}
DEPS = {
    "vehicle": {},  # state outputs only
    "track": {"kappa": {"s_station"}, "dkappa_ds": {"s_station"}, "phi_se": {"s_station"},
              "dphi_se_ds": {"s_station"}},
    "wheelrail": {c.output: set(WR_INPUTS) for c in DEFAULT_CONNECTIONS
                  if c.source == "wheelrail"},
}


def index(plan, kind, role, row):
    for k, op in enumerate(plan):
        if isinstance(op, kind) and op.role == role and row in op.rows:
            return k
    raise AssertionError(f"{kind.__name__} {role}.{row} not in plan")


def test_default_plan_order():
    plan = transfer_plan(DEFAULT_CONNECTIONS, DEPS, ROLES)
    # the station positions reach the track before its geometry is read
    assert index(plan, Read, "vehicle", "s_station") < index(plan, Write, "track", "s_station")
    assert index(plan, Write, "track", "s_station") < index(plan, Read, "track", "kappa")
    # the contact FMU gets all its inputs before its outputs are read
    first_wr_get = index(plan, Read, "wheelrail", "Fy_ws")
    for row in WR_INPUTS:
        assert index(plan, Write, "wheelrail", row) < first_wr_get
    # its outputs go to the vehicle at the end
    assert index(plan, Write, "vehicle", "Fy_ws") > first_wr_get
    # every connection is copied exactly once
    copied = [c for op in plan if isinstance(op, Copy) for c in op.connections]
    assert sorted(map(repr, copied)) == sorted(map(repr, DEFAULT_CONNECTIONS))


def test_plan_is_small():
    plan = transfer_plan(DEFAULT_CONNECTIONS, DEPS, ROLES)
    gets = [op.role for op in plan if isinstance(op, Read)]
    sets = [op.role for op in plan if isinstance(op, Write)]
    # each FMU is read once, each set once: stations, contact inputs, contact forces
    assert gets == ["vehicle", "track", "wheelrail"]
    assert sets == ["track", "wheelrail", "vehicle"]


def test_reads_merge_within_their_slack_with_vehicle_feedthrough():
    geom = {"kappa", "dkappa_ds", "phi_se", "dphi_se_ds"}
    deps = {**DEPS, "vehicle": {"Q_L": geom, "Q_R": geom}}  # as Vehicle.fmu declares
    plan = transfer_plan(DEFAULT_CONNECTIONS, deps, ROLES)
    gets = [(op.role, op.rows) for op in plan if isinstance(op, Read)]
    assert [g[0] for g in gets] == ["vehicle", "track", "vehicle", "wheelrail"]
    assert set(gets[2][1]) >= {"Q_L", "Q_R"}  # the loads after the geometry is set
    assert index(plan, Write, "vehicle", "kappa") < index(plan, Read, "vehicle", "Q_L")


def test_the_default_wiring_has_no_algebraic_loop():
    geom = {"kappa", "dkappa_ds", "phi_se", "dphi_se_ds"}
    deps = {**DEPS, "vehicle": {"Q_L": geom, "Q_R": geom}}  # as the built FMUs declare
    assert algebraic_loops(DEFAULT_CONNECTIONS, deps) == []


#: the cut of the first design: massless rails in Track, the rail force fed back to it
LOOPED = DEFAULT_CONNECTIONS + (
    Connection("wheelrail", "F_rail_L", "track", "F_rail_L"),
    Connection("track", "v_rail_L", "wheelrail", "v_rail_L"),
)
LOOPED_DEPS = {**DEPS, "track": {**DEPS["track"], "v_rail_L": {"F_rail_L"}},
               "wheelrail": {**DEPS["wheelrail"],
                             "F_rail_L": set(WR_INPUTS) | {"v_rail_L"},
                             "Fy_ws": set(WR_INPUTS) | {"v_rail_L"}}}


def test_a_looped_wiring_is_found_and_named():
    loops = algebraic_loops(LOOPED, LOOPED_DEPS)
    assert len(loops) == 1
    names = {f"{c.source}.{c.output}->{c.target}.{c.input}" for c in loops[0]}
    assert names == {"wheelrail.F_rail_L->track.F_rail_L", "track.v_rail_L->wheelrail.v_rail_L"}
    with pytest.raises(InterfaceError, match=r"1 algebraic loop\(s\).*\n  - "
                       r"(wheelrail.F_rail_L -> track.F_rail_L; track.v_rail_L -> "
                       r"wheelrail.v_rail_L|track.v_rail_L -> wheelrail.v_rail_L; "
                       r"wheelrail.F_rail_L -> track.F_rail_L)"):
        transfer_plan(LOOPED, LOOPED_DEPS, ROLES)


def test_a_vehicle_feedthrough_of_the_contact_forces_closes_a_loop():
    # a Vehicle whose wheel loads depended on the contact forces at the same instant
    deps = {**DEPS, "vehicle": {"Q_L": {"Fy_ws"}, "Q_R": {"Fy_ws"}}}
    loops = algebraic_loops(DEFAULT_CONNECTIONS, deps)
    assert len(loops) == 1
    rows = {(c.source, c.output) for c in loops[0]}
    assert ("wheelrail", "Fy_ws") in rows and ("vehicle", "Q_L") in rows


def test_a_self_loop_is_a_loop():
    conns = (Connection("track", "y", "track", "u"),)
    assert algebraic_loops(conns, {"track": {"y": {"u"}}}) == [list(conns)]
    assert algebraic_loops(conns, {"track": {}}) == []


def test_non_loop_dependency_is_respected():
    conns = (Connection("vehicle", "x", "track", "u"), Connection("track", "y", "wheelrail", "v"))
    deps = {"track": {"y": {"u"}}}
    plan = transfer_plan(conns, deps, ROLES)
    assert [type(op) for op in plan] == [Read, Copy, Write, Read, Copy, Write]


def _any_type(role, row, read_rows):
    return True


def test_widened_rows_join_the_last_read_of_their_role_only():
    plan = transfer_plan(DEFAULT_CONNECTIONS, DEPS, ROLES)
    wide = widen_reads(plan, {"wheelrail": ["Y_R", "Fy_ws", "Y_R"], "nobody": ["x"],
                              "track": ["kappa"]}, _any_type)
    assert len(wide) == len(plan)  # no FMI call added
    reads = [op for op in wide if isinstance(op, Read) and op.role == "wheelrail"]
    assert reads[-1].rows.count("Y_R") == 1 and reads[-1].rows.count("Fy_ws") == 1
    assert [op for op in wide if isinstance(op, Read) and op.role == "track"] == [
        op for op in plan if isinstance(op, Read) and op.role == "track"]
    # a row another type would need another call: left out
    assert widen_reads(plan, {"wheelrail": ["mode"]}, lambda *a: False) == plan


def test_final_rows_are_those_no_later_write_can_change():
    deps = {**DEPS, "vehicle": {"Q_L": {"kappa"}}}  # wheel loads on the geometry
    plan = (Read("vehicle", ("Q_L", "y_ws")), Write("vehicle", ("kappa",)),
            Read("track", ("kappa",)))
    assert final_rows(plan, deps) == {("vehicle", "y_ws"), ("track", "kappa")}
    # Jacobi: every read comes before the writes; outputs with feedthrough go stale
    jac = jacobi_plan(DEFAULT_CONNECTIONS, ROLES)
    fin = final_rows(jac, DEPS)
    assert ("wheelrail", "Fy_ws") not in fin and ("vehicle", "y_ws") in fin
    assert ("track", "kappa") not in fin
