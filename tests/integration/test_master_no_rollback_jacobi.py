"""Master options used by the benchmarks and the libcosim comparison: no rollback, Jacobi."""

from __future__ import annotations

import pytest
from conftest import SWITCH_TIMES

from railcosim.orchestrator.cosim.connections import DEFAULT_CONNECTIONS
from railcosim.orchestrator.cosim.master import Master
from railcosim.orchestrator.cosim.step_policies import (
    FixedPolicy,
    FixedPolicyParams,
    SwitchLocator,
    SwitchLocatorParams,
)
from railcosim.orchestrator.cosim.system import ROLES, default_system
from railcosim.orchestrator.cosim.transfer_plan import Copy, Read, Write, jacobi_plan

PARAMS = {"track": {"curve_degrees": 10.0, "tangent_length": 50.0}, "vehicle": {}}
H = 0.5e-3


def master(fake_fmus, **kw):
    return Master(default_system(paths=fake_fmus, parameters=PARAMS),
                  policy=FixedPolicy(FixedPolicyParams(H)),
                  locator=SwitchLocator(SwitchLocatorParams(locate=False)), **kw)


@pytest.mark.parametrize("transfer", ["ordered", "jacobi"])
def test_without_rollback_every_step_is_accepted_and_switches_end_a_step(fake_fmus, transfer):
    with master(fake_fmus, transfer=transfer) as m:
        m.setup()
        m.run(0.3)
        st = m.stats
    assert st.rejected == 0
    assert st.accepted == round(0.3 / H)
    assert st.min_step_s == pytest.approx(H) and st.max_step_s == pytest.approx(H)
    # each switch is recorded at the end of the step that crossed it (Jacobi: a step later)
    late = 2 if transfer == "jacobi" else 1
    for change, t_switch in zip(st.mode_changes[:4], SWITCH_TIMES, strict=True):
        assert t_switch <= change.t_s <= t_switch + late * H + 1e-12
        assert change.t_s - change.t_left_s == pytest.approx(H)


def test_jacobi_plan_reads_everything_before_setting_anything():
    plan = jacobi_plan(DEFAULT_CONNECTIONS, ROLES)
    assert [type(op) for op in plan] == [Read] * 3 + [Copy] + [Write] * 3
    assert {c.output for c in DEFAULT_CONNECTIONS if c.source == "wheelrail"} == set(
        next(op.rows for op in plan if isinstance(op, Read) and op.role == "wheelrail"))


def test_unknown_transfer_mode_is_refused(fake_fmus):
    with pytest.raises(ValueError, match="transfer = 'gauss'; allowed: 'ordered', 'jacobi'"):
        master(fake_fmus, transfer="gauss")
