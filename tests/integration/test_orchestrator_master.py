"""The master on fake FMUs with known switching instants (plus the real Track.fmu)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SWITCH_TIMES

from railcosim.orchestrator.cosim.master import Master
from railcosim.orchestrator.cosim.observers import Log, Observer, Recorder
from railcosim.orchestrator.cosim.step_policies import (
    FixedPolicy,
    FixedPolicyParams,
    StepDoublingParams,
    StepDoublingPolicy,
    SwitchLocator,
    SwitchLocatorParams,
)
from railcosim.orchestrator.cosim.system import default_system
from railcosim.orchestrator.errors import CoSimulationError, InterfaceError

PARAMS = {"track": {"curve_degrees": 10.0, "tangent_length": 50.0}, "vehicle": {}}


def make_master(fake_fmus, observers=(), policy=None, tol=1e-5, vehicle=None, **kw):
    params = {**PARAMS, "vehicle": dict(vehicle or {})}
    system = default_system(paths=fake_fmus, parameters=params)
    return Master(system, policy=policy, observers=observers,
                  locator=SwitchLocator(SwitchLocatorParams(tolerance_s=tol)), **kw)


def all_outputs(master) -> dict[str, np.ndarray]:
    return {f"{role}.{r.name}": np.array(inst.get(r.name))
            for role, inst in master.instances.items() for r in inst.output_rows()}


def test_bisection_brackets_every_switch_within_tolerance(fake_fmus):
    tol = 1e-5
    with make_master(fake_fmus, tol=tol) as m:
        m.setup()
        stats = m.run(0.3)
    changes = stats.mode_changes
    assert [c.wheelset for c in changes] == [1, 2, 3, 4]
    assert all((c.old, c.new) == (0, 2) for c in changes)
    for c, t_switch in zip(changes, SWITCH_TIMES, strict=True):
        assert c.t_left_s <= t_switch + 1e-12
        assert c.t_s >= t_switch - 1e-12
        assert c.t_s - c.t_left_s <= tol
    assert stats.rejected >= 4 and stats.rejected == len(stats.rejections)
    assert all(r.reason == "mode" for r in stats.rejections)
    assert stats.min_step_s <= tol and stats.max_step_s == pytest.approx(0.75e-3)


@pytest.mark.parametrize("tol", [1e-4, 1e-6])
def test_tolerance_is_a_parameter(fake_fmus, tol):
    with make_master(fake_fmus, tol=tol) as m:
        m.setup()
        stats = m.run(0.1)
    (c,) = stats.mode_changes
    assert c.t_left_s <= SWITCH_TIMES[0] <= c.t_s
    assert c.t_s - c.t_left_s <= tol


def test_paper_policy_steps_follow_the_modes(fake_fmus):
    log = Log()
    with make_master(fake_fmus, observers=[log]) as m:
        m.setup()
        stats = m.run(0.12)
    t_switch = stats.mode_changes[0].t_s
    steps = [(t * 1e-9, h * 1e-9) for kind, (t, h) in
             ((k, v) for k, v in log.events if k == "step")]
    before = {round(h, 12) for t, h in steps if t < t_switch - 1e-3}
    after = {round(h, 12) for t, h in steps if t > t_switch + 1e-3 and t < 0.12 - 1e-9}
    assert before == {0.75e-3}
    assert after == {0.5e-3}


class RestoreChecker(Observer):
    """After every restore, every FMU output and master buffer equals the values at t."""

    def __init__(self):
        self.at: dict[int, tuple] = {}
        self.checked = 0

    def on_start(self, master):
        self.at[master.t_ns] = (all_outputs(master), [b.copy() for b in master.execution.buffers])

    def on_step(self, master, t_ns, h_ns):
        self.at = {t_ns: (all_outputs(master), [b.copy() for b in master.execution.buffers])}

    def on_restore(self, master, t_ns):
        outs, bufs = self.at[t_ns]
        now = all_outputs(master)
        assert now.keys() == outs.keys()
        for k in outs:
            assert np.array_equal(now[k], outs[k]), k  # bit for bit
        for a, b in zip(master.execution.buffers, bufs, strict=True):
            assert np.array_equal(a, b)
        self.checked += 1


def test_rollback_restores_every_output_bit_for_bit(fake_fmus):
    checker = RestoreChecker()
    with make_master(fake_fmus, observers=[checker]) as m:
        m.setup()
        stats = m.run(0.25)
    assert checker.checked == stats.rejected > 0


def test_restore_then_restep_is_identical(fake_fmus):
    with make_master(fake_fmus) as m:
        m.setup()
        m.run(0.05)
        t = m.t_ns
        ex = m.execution
        snap = ex.save(1, t)
        ex.step(t, 750_000)
        first = all_outputs(m)
        ex.restore(snap)
        ex.step(t, 750_000)
        second = all_outputs(m)
        ex.free(snap)
    for k in first:
        assert np.array_equal(first[k], second[k]), k


def test_two_runs_are_identical(fake_fmus):
    cols = []
    for _ in range(2):
        rec = Recorder()
        with make_master(fake_fmus, observers=[rec]) as m:
            m.setup()
            m.run(0.2)
        cols.append(rec.columns())
    assert cols[0].keys() == cols[1].keys()
    for k in cols[0]:
        assert np.array_equal(cols[0][k], cols[1][k]), k


def test_recorder_decimation_bounds_samples_and_keeps_mode_changes(fake_fmus):
    rec = Recorder(decimation=10, peak_rows=[("wheelrail", "F_rail_R")])
    with make_master(fake_fmus, observers=[rec]) as m:
        m.setup()
        stats = m.run(0.2)
    n = rec.n_samples
    assert n <= 1 + stats.accepted // 10 + len(stats.mode_changes)
    t = rec.columns()["t_s"]
    for c in stats.mode_changes:
        assert np.any(t == c.t_s)
    peak, when = rec.peak_table()["wheelrail.F_rail_R[1]"]
    assert peak > 0 and 0 < when <= 0.2 + 1e-12


def test_fixed_policy(fake_fmus):
    log = Log()
    with make_master(fake_fmus, observers=[log],
                     policy=FixedPolicy(FixedPolicyParams(step_s=1e-3))) as m:
        m.setup()
        stats = m.run(0.07)  # before the first switch
    hs = {h for k, (t, h) in log.events if k == "step"}
    assert hs == {1_000_000}
    assert stats.accepted == 70 and stats.rejected == 0


def test_step_doubling_grows_on_smooth_motion_and_locates_switches(fake_fmus):
    pol = StepDoublingPolicy(StepDoublingParams(initial_step_s=1e-4, max_step_s=2e-3))
    with make_master(fake_fmus, policy=pol) as m:
        m.setup()
        stats = m.run(0.2)
    assert stats.max_step_s == pytest.approx(2e-3)
    changes = stats.mode_changes
    assert [c.wheelset for c in changes] == [1, 2, 3]
    for c, ts in zip(changes, SWITCH_TIMES, strict=False):
        assert c.t_left_s <= ts <= c.t_s and c.t_s - c.t_left_s <= 1e-5


def test_step_doubling_rejects_on_error(fake_fmus):
    # the fake yaw integrates the force: a tight tolerance forces error rejections
    pol = StepDoublingPolicy(StepDoublingParams(initial_step_s=2e-3, rtol=0.0, atol=1e-15,
                                                min_step_s=1e-4, max_step_s=2e-3))
    with make_master(fake_fmus, policy=pol) as m:
        m.setup()
        stats = m.run(0.1)
    assert stats.rejected_error > 0
    assert stats.min_step_s < 2e-3


def test_interface_check_names_every_problem(fake_fmus):
    swapped = {**fake_fmus, "wheelrail": fake_fmus["vehicle"]}  # a vehicle as contact FMU
    m = Master(default_system(paths=swapped, parameters=PARAMS))
    with pytest.raises(InterfaceError) as info:
        m.setup()
    msg = str(info.value)
    for name in ("'mode'", "'Fy_ws'", "'k_rail_L'", "'kappa_ws'", "'Q_L'"):
        assert name in msg
    assert "wheelrail" in msg
    assert "causality 'output', required 'input'" in msg  # y_ws is an output of a vehicle


def test_missing_fmu_and_unknown_parameter_are_reported_together(fake_fmus, tmp_path):
    paths = {**fake_fmus, "track": tmp_path / "NoTrack.fmu"}
    params = {**PARAMS, "vehicle": {"y_rat": -0.1}}
    with pytest.raises(InterfaceError) as info:
        Master(default_system(paths=paths, parameters=params)).setup()
    msg = str(info.value)
    assert "NoTrack.fmu does not exist" in msg
    assert "no parameter 'y_rat'; did you mean 'y_rate'?" in msg


def test_fmu_error_mid_run_raises_with_instance_function_and_time(fake_fmus):
    rec = Recorder()
    with make_master(fake_fmus, observers=[rec], vehicle={"fail_time": 0.05}) as m:
        m.setup()
        with pytest.raises(CoSimulationError) as info:
            m.run(0.2)
        stats = m.stats
    msg = str(info.value)
    assert "vehicle: fmi2DoStep" in msg and "fail_time" in msg
    assert stats.t_reached_s <= 0.05 + 1e-12 and stats.t_reached_s > 0.04
    assert rec.columns()["t_s"][-1] == pytest.approx(stats.t_reached_s)


def test_a_wiring_with_an_algebraic_loop_is_refused_before_anything_runs(fake_builds,
                                                                          fake_fmus):
    # a vehicle whose wheel loads depend on the contact forces at the same instant
    paths = {**fake_fmus, "vehicle": fake_builds["FakeLoopVehicle"]}
    m = Master(default_system(paths=paths, parameters=PARAMS))
    with pytest.raises(InterfaceError) as info:
        m.setup()
    msg = str(info.value)
    assert msg.startswith("1 algebraic loop(s) across FMU boundaries")
    for conn in ("vehicle.Q_L -> wheelrail.Q_L", "vehicle.Q_R -> wheelrail.Q_R",
                 "wheelrail.Fy_ws -> vehicle.Fy_ws"):
        assert conn in msg
    assert "wheelrail.Mz_ws" not in msg  # only the connections on the loop
    assert m.instances == {} and m.stats.accepted == 0  # nothing was initialised or run


DERIVATIVES = ("dFy_dvy_ws", "dFy_dy_ws", "dMz_ddpsi_ws", "dTspin_domega_ws")


def test_contact_derivatives_estimated_when_the_contact_does_not_give_them(fake_fmus):
    from railcosim.orchestrator.cosim.connections import DEFAULT_CONNECTIONS
    from railcosim.orchestrator.cosim.manipulators import JacobianParams
    from railcosim.orchestrator.cosim.system import SystemDescription

    params = {**PARAMS, "wheelrail": {"c_fy": 3.0e5, "c_t": 2.0e4}}
    base = default_system(paths=fake_fmus, parameters=params)
    system = SystemDescription(base.components, tuple(
        c for c in DEFAULT_CONNECTIONS if c.input not in DERIVATIVES))
    with Master(system, jacobian=JacobianParams(every=5)) as m:
        m.setup()
        m.run(0.01)
        ve = m.instances["vehicle"]
        np.testing.assert_allclose(ve.get("dFy_dvy_ws"), -3.0e5, rtol=1e-6)
        np.testing.assert_allclose(ve.get("dTspin_domega_ws"), -2.0e4, rtol=1e-6)
        np.testing.assert_allclose(ve.get("dMz_ddpsi_ws"), 0.0, atol=1e-6)
        stats = m.stats
    assert stats.jacobian_updates == -(-stats.accepted // 5)  # every 5th step


def test_the_built_fmus_pass_their_role_checks_and_take_the_scenario(fmu_path):
    """The real Track, WheelRail and Vehicle FMUs against the role interfaces."""
    from pathlib import Path

    from railcosim.orchestrator.study.runner import build_system
    from railcosim.orchestrator.study.scenario import load_scenario

    paper = Path(__file__).resolve().parents[2] / "scenarios" / "paper"
    sc = load_scenario(paper / "conventional_new_aar.toml")
    paths = {r: fmu_path(i) for r, i in (("track", "Track"), ("wheelrail", "WheelRail"),
                                          ("vehicle", "Vehicle"))}
    sc = sc.with_updates(fmu_paths=paths)
    system = build_system(sc)
    assert system.components["vehicle"].parameters["truck_design"] == "conventional"
    assert system.components["wheelrail"].parameters["profile_pair"] == "new_aar"
    assert system.components["vehicle"].parameters["s0"] == pytest.approx(100 * 0.3048)
    with Master(system) as m:
        m.setup()  # raises InterfaceError naming every mismatch
        # every contact derivative reaches the Vehicle: from WheelRail or estimated
        given = {c.input for c in system.connections if c.target == "vehicle"}
        estimated = {r[2] for r in m.jacobian.rows} if m.jacobian is not None else set()
        assert {"dFy_dvy_ws", "dTspin_domega_ws", "dMz_ddpsi_ws"} <= given | estimated
        assert list(m.modes) == [0, 0, 0, 0]


def test_contact_derivatives_from_the_contact_fmu_are_not_estimated(fake_fmus):
    from railcosim.orchestrator.cosim.connections import Connection
    from railcosim.orchestrator.cosim.system import SystemDescription

    params = {**PARAMS, "wheelrail": {"c_fy": 3.0e5, "c_t": 2.0e4}}
    base = default_system(paths=fake_fmus, parameters=params)
    conns = tuple(c for c in base.connections if c.input not in DERIVATIVES) + tuple(
        Connection("wheelrail", d, "vehicle", d) for d in DERIVATIVES)
    with Master(SystemDescription(base.components, conns)) as m:
        m.setup()
        assert m.jacobian is None or not m.jacobian.active
        m.run(0.01)
        ve = m.instances["vehicle"]
        np.testing.assert_array_equal(ve.get("dFy_dvy_ws"), -3.0e5)
        np.testing.assert_array_equal(ve.get("dFy_dy_ws"), -1.0e6)
        assert m.stats.jacobian_updates == 0


def _fmi_calls(monkeypatch, fake_fmus, observers, t_end):
    """FMI calls (fmpy's ``_call``) of a run of the fake system, by function."""
    import collections

    import fmpy.fmi1 as f1

    counts: collections.Counter = collections.Counter()
    call = f1._FMU._call

    def counting(self, fname, *args):
        counts[fname] += 1
        return call(self, fname, *args)

    monkeypatch.setattr(f1._FMU, "_call", counting)
    with make_master(fake_fmus, observers=observers) as m:
        m.setup()
        st = m.run(t_end)
    monkeypatch.setattr(f1._FMU, "_call", call)
    return counts, st


def test_recording_every_output_and_peak_costs_no_fmi_call(monkeypatch, fake_fmus):
    t_end = SWITCH_TIMES[1] + 0.01
    bare, st0 = _fmi_calls(monkeypatch, fake_fmus, [], t_end)
    rec = Recorder(decimation=1, peak_rows=(("wheelrail", "Fy_ws"),))
    recorded, st1 = _fmi_calls(monkeypatch, fake_fmus, [rec], t_end)
    assert (st1.accepted, st1.rejected) == (st0.accepted, st0.rejected)
    get = ("fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean")
    assert {f: recorded[f] for f in get} == {f: bare[f] for f in get}
    assert rec.n_samples >= st1.accepted  # every step recorded, from the master's buffers
    # the snapshot of every step overwrites the last one: states are freed only at the end
    # and when the algorithm drops a bracket's snapshot
    assert recorded["fmi2FreeFMUstate"] < st1.accepted / 10
