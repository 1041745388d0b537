"""The monolithic engine (m) runs the FMUs' model code as the master does, without FMI.

The second master here is the co-simulation master itself: (m) takes the same
steps with the same policy, rejections and bisection, and its results must be
bit-identical to the master's (docs/orchestrator.md, "The floor").
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import SWITCH_TIMES

from railcosim.orchestrator.cosim.master import Master
from railcosim.orchestrator.cosim.observers import Recorder
from railcosim.orchestrator.cosim.step_policies import SwitchLocator, SwitchLocatorParams
from railcosim.orchestrator.cosim.system import default_system

# the floor engine of the speed figures lives with the benchmarks (benchmarks/bench_engines.py)
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from monolithic_engine import MonolithicEngine  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PARAMS = {"track": {"curve_degrees": 10.0, "tangent_length": 50.0}, "vehicle": {}}


def _same_columns(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> list[str]:
    assert a.keys() == b.keys()
    return [k for k in a if not np.array_equal(a[k], b[k])]


def test_fake_system_bit_identical_to_the_master_across_every_switch(fake_fmus):
    system = default_system(paths=fake_fmus, parameters=PARAMS)
    t_end = SWITCH_TIMES[-1] + 0.02
    rec_a, rec_m = Recorder(peak_rows=(("wheelrail", "Fy_ws"),)), Recorder(
        peak_rows=(("wheelrail", "Fy_ws"),))
    locator = SwitchLocator(SwitchLocatorParams(tolerance_s=1e-5))
    with Master(system, locator=locator, observers=[rec_a]) as m:
        m.setup()
        st_a = m.run(t_end)
    eng = MonolithicEngine(system, locator=SwitchLocator(SwitchLocatorParams(tolerance_s=1e-5)),
                           observers=[rec_m])
    st_m = eng.run(t_end)
    assert len(st_a.mode_changes) == 4 and st_a.rejected > 0  # the test sees every switch
    assert (st_m.accepted, st_m.rejected) == (st_a.accepted, st_a.rejected)
    assert st_m.mode_changes == st_a.mode_changes
    assert _same_columns(rec_a.columns(), rec_m.columns()) == []
    assert rec_m.peak_table() == rec_a.peak_table()


def test_demo_summary_bit_identical_to_the_master_through_the_first_flange_contact():
    from monolithic_engine import run_monolithic_scenario

    from railcosim.orchestrator.study.runner import default_fmu_dir, run_scenario
    from railcosim.orchestrator.study.scenario import load_scenario

    if not (default_fmu_dir() / "WheelRail.fmu").is_file():
        pytest.skip("needs the built FMUs (make build)")
    sc = load_scenario(ROOT / "scenarios/paper/conventional_new_aar.toml").with_updates(
        t_end_s=1.1)  # wheelset 1 reaches the flange at about 1.074 s
    ra, rm = run_scenario(sc), run_monolithic_scenario(sc)
    assert ra.stats.mode_changes and ra.stats.rejected > 0
    drop = ("wall_time_s", "real_time_factor")
    assert {k: v for k, v in rm.summary.items() if k not in drop} == {
        k: v for k, v in ra.summary.items() if k not in drop}
    assert _same_columns(ra.columns, rm.columns) == []
