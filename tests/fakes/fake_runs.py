"""Fake run functions and summaries for the sweep and report tests (no FMUs).

:func:`fake_summary` builds a summary.json that validates against
``orchestrator/report/summary.schema.json`` from values in the paper's units.
:func:`fake_run` is a picklable run function for
:func:`railcosim.orchestrator.study.sweep.execute` (``run_fn(scenario, out_dir)``):
it writes that summary for the scenario, or fails on purpose, chosen by the
scenario's friction coefficient (see :data:`BEHAVIOUR`). Each call is counted
in ``<out_dir>/fake_calls`` so tests can see which runs were executed.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

LBF_N = 4.4482216152605

#: friction coefficient -> what fake_run does
BEHAVIOUR = {
    0.11: "incomplete",  # returns complete: false with an error (an FMU failed part-way)
    0.12: "railcosim_error",  # raises CoSimulationError (recorded, not retried)
    0.13: "exception",  # raises RuntimeError (Dask retries once, then recorded)
    0.14: "die",  # kills its worker process (retried once, then KilledWorker)
    0.15: "slow",  # takes SLOW_S before writing (to be interrupted)
}
SLOW_S = 2.0


def fake_summary(name: str, truck: str = "conventional", profile: str = "new_aar", *,
                 force_lb: tuple[float, float] | None = (4520.0, 5270.0),
                 work_ftlb_ft: tuple[float, float] | None = (87.0, 93.0),
                 radius_m: float | None = 174.8594, spiral_m: float = 150 * 0.3048,
                 speed_m_s: float = 45 * 0.3048, t_end_s: float = 6.25,
                 complete: bool = True, error: str | None = None,
                 wall_time_s: float = 1.5, accepted: int = 1000, rejected: int = 7) -> dict:
    """A schema-valid summary; force [lb] and work [ft*lb/ft] as (steady, peak)."""
    def si(pair, i):
        return None if pair is None else pair[i] * LBF_N

    ws = [{"first_two_point_time_s": 1.0 + 0.1 * i, "two_point_intervals_s": [[1.0, 2.0]],
           "max_abs_lateral_m": 0.008, "steady_lateral_m": -0.008, "max_abs_aoa_rad": 0.01,
           "steady_aoa_rad": -0.007} for i in range(4)]
    return {
        "scenario": name, "truck": truck, "profile": profile, "curve_radius_m": radius_m,
        "spiral_length_m": spiral_m, "speed_m_s": speed_m_s, "t_end_s": t_end_s,
        "leading_outer_wheel": {
            "lateral_force_steady_N": si(force_lb, 0), "lateral_force_peak_N": si(force_lb, 1),
            "lateral_force_peak_time_s": None if force_lb is None else 1.2,
            "work_steady_J_per_m": si(work_ftlb_ft, 0), "work_peak_J_per_m": si(work_ftlb_ft, 1),
        },
        "front_truck_work_steady_J_per_m": 1000.0, "front_truck_work_peak_J_per_m": 1500.0,
        "vehicle_work_steady_J_per_m": 2000.0, "vehicle_work_peak_J_per_m": 3000.0,
        "wheelsets": ws,
        "steps": {"accepted": accepted, "rejected": rejected, "mode_changes": 3,
                  "min_step_s": 1e-5, "max_step_s": 7.5e-4},
        "wall_time_s": wall_time_s, "real_time_factor": t_end_s / wall_time_s,
        "complete": complete, "error": error,
        "t_reached_s": t_end_s, "steady_window_s": 0.5,
        "timeseries_units": {"t_s": "s", "wheelrail.Y_R[1]": "N"},
        "wear": None,
    }


def write_summary(out_dir: Path, summary: dict) -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = out / "summary.json"
    p.write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return p


def calls(out_dir: Path) -> int:
    try:
        return int((Path(out_dir) / "fake_calls").read_text())
    except (OSError, ValueError):
        return 0


def fake_run(scenario, out_dir: Path) -> dict:
    """Write a fake summary for ``scenario`` into ``out_dir`` (or fail, see BEHAVIOUR)."""
    from railcosim.orchestrator.errors import CoSimulationError

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "fake_calls").write_text(str(calls(out) + 1))
    what = BEHAVIOUR.get(round(scenario.friction, 6))
    if what == "die":
        os._exit(17)
    if what == "exception":
        raise RuntimeError("fake: an unexpected bug in the run")
    if what == "railcosim_error":
        raise CoSimulationError("fake: Vehicle fmi2DoStep failed at t = 0.1 s, h = 5e-4 s")
    time.sleep(SLOW_S if what == "slow" else 0.05)
    spiral_ft = scenario.track.spiral_length_m / 0.3048
    summary = fake_summary(scenario.name, scenario.truck, scenario.profile,
                           force_lb=(4000.0 + spiral_ft, 5000.0 + spiral_ft),
                           radius_m=scenario.track.radius_m,
                           spiral_m=scenario.track.spiral_length_m,
                           speed_m_s=scenario.speed_m_s, t_end_s=scenario.t_end_s,
                           complete=what != "incomplete",
                           error="fake: WheelRail diverged at t = 0.2 s"
                           if what == "incomplete" else None)
    write_summary(out, summary)
    return summary
