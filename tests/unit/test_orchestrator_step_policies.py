"""Step policies and the switch locator (times in integer nanoseconds)."""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.orchestrator.cosim.step_policies import (
    FixedPolicy,
    FixedPolicyParams,
    PaperPolicy,
    PaperPolicyParams,
    StepDoublingParams,
    StepDoublingPolicy,
    SwitchLocator,
    SwitchLocatorParams,
    make_policy,
    to_ns,
    to_s,
)


def test_paper_policy_uses_the_studys_steps():
    p = PaperPolicy()
    assert p.propose(0, np.zeros(4, dtype=np.int32)) == 750_000
    assert p.propose(0, np.array([0, 0, 2, 0], dtype=np.int32)) == 500_000
    assert p.propose(0, np.array([1, 0, 0, 0], dtype=np.int32)) == 500_000
    assert not p.error_control


def test_fixed_policy_ignores_modes():
    p = FixedPolicy(FixedPolicyParams(step_s=2e-4))
    assert p.propose(5, np.array([2, 2, 2, 2])) == p.propose(7, np.zeros(4)) == 200_000


@pytest.mark.parametrize("bad", [0.0, -1e-3, 2.0, float("nan")])
def test_policy_params_are_validated(bad):
    with pytest.raises(ValueError, match="allowed"):
        FixedPolicyParams(step_s=bad)
    with pytest.raises(ValueError, match="tread_step_s"):
        PaperPolicyParams(tread_step_s=bad)


def test_step_doubling_grows_shrinks_and_respects_bounds():
    p = StepDoublingPolicy(StepDoublingParams(initial_step_s=1e-3, min_step_s=1e-4,
                                              max_step_s=4e-3))
    assert p.propose(0, np.zeros(4)) == 1_000_000
    accept, h = p.judge(0.0, 1_000_000)
    assert accept and h == 2_000_000  # max_factor 2
    accept, h = p.judge(1e-8, 4_000_000)
    assert accept and h == 4_000_000  # clipped at max_step
    accept, h = p.judge(100.0, 4_000_000)
    assert not accept and h == 800_000  # min_factor 0.2
    # (p+1)-th root scaling with p = 1: err 4 -> factor 0.9/2
    accept, h = p.judge(4.0, 1_000_000)
    assert not accept and h == 450_000
    accept, h = p.judge(1e6, 100_000)  # at min_step: accepted anyway
    assert accept and h == 100_000
    state = p.get_state()
    p.judge(0.0, 100_000)
    p.set_state(state)
    assert p.propose(0, np.zeros(4)) == state


def test_step_doubling_params_collect_problems():
    with pytest.raises(ValueError, match="min_step_s <= initial_step_s"):
        StepDoublingParams(initial_step_s=1e-6, min_step_s=1e-5)


def test_make_policy_names_the_allowed_ones():
    assert isinstance(make_policy("paper"), PaperPolicy)
    assert make_policy("fixed", {"step_s": 1e-3}).propose(0, np.zeros(4)) == 1_000_000
    with pytest.raises(ValueError, match="allowed: paper, coarse_tread, fixed, step_doubling"):
        make_policy("rk45")


def test_coarse_tread_policy_is_the_paper_policy_with_the_measured_tread_step():
    from railcosim.orchestrator.cosim.step_policies import COARSE_TREAD_STEP_S

    p = make_policy("coarse_tread", {"flange_step_s": 0.4e-3})
    assert p.name == "coarse_tread"
    assert p.propose(0, np.zeros(4, dtype=np.int32)) == to_ns(COARSE_TREAD_STEP_S)
    assert p.propose(0, np.array([0, 2, 0, 0])) == 400_000
    with pytest.raises(ValueError, match="tread_step_s"):
        make_policy("coarse_tread", {"tread_step_s": 2.0})


def test_nanosecond_time():
    assert to_ns(0.75e-3) == 750_000
    assert to_ns(1e-5) == 10_000
    assert to_s(1_500_000_000) == 1.5
    # accumulating integer steps never drifts
    assert sum([to_ns(0.75e-3)] * 4000) == to_ns(3.0)


def test_locator_midpoint_is_integer_and_inside():
    loc = SwitchLocator(SwitchLocatorParams(tolerance_s=1e-5))
    assert loc.tolerance_ns == 10_000
    m = loc.midpoint(1_000_001, 1_000_004)
    assert isinstance(m, int) and 1_000_001 < m < 1_000_004
    with pytest.raises(ValueError, match="tolerance_s"):
        SwitchLocatorParams(tolerance_s=0.0)
