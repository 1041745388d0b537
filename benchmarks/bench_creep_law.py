"""Cost and effect of the creep law on the demo run (docs/calibration.md, "Creep law").

Runs the demo scenario (conventional truck, new AAR, 10 deg) by co-simulation with
``[contact] creep_law = "kalker_cubic"`` and ``"fastsim"``, alternating, twice each,
in this process, and prints each run's wall time, the ratio of the best of each
(a shared machine's load varies), and the leading outer wheel's force and work.
Needs the built FMUs (``make build``).

Run: ``.venv/bin/python benchmarks/bench_creep_law.py`` (about 4 x 1 min on a quiet machine).
"""

from __future__ import annotations

import time

from railcosim.fmus.common.units import LBF
from railcosim.orchestrator.cli.run import DEMO_SCENARIO
from railcosim.orchestrator.study.locations import paper_dir
from railcosim.orchestrator.study.runner import run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

LB, FTLB_PER_FT = LBF, LBF  # N per lb; (J/m) per (ft*lb/ft)
REPEAT = 2  #: runs per law, alternating; the best wall time of each is compared


def main() -> None:
    path = paper_dir() / DEMO_SCENARIO
    walls: dict[str, float] = {}
    for law in ("kalker_cubic", "fastsim") * REPEAT:
        sc = load_scenario(path, {"contact.creep_law": law})
        t0 = time.perf_counter()
        res = run_scenario(sc)
        wall = time.perf_counter() - t0
        walls[law] = min(wall, walls.get(law, wall))
        lo = res.summary["leading_outer_wheel"]
        print(f"{law:12s}: wall {wall:6.1f} s, complete {res.complete}; leading outer "
              f"wheel force steady/peak {lo['lateral_force_steady_N'] / LB:.0f}/"
              f"{lo['lateral_force_peak_N'] / LB:.0f} lb, work steady/peak "
              f"{lo['work_steady_J_per_m'] / FTLB_PER_FT:.1f}/"
              f"{lo['work_peak_J_per_m'] / FTLB_PER_FT:.1f} ft*lb/ft")
    print(f"fastsim / kalker_cubic wall time (best of {REPEAT} each): "
          f"{walls['fastsim'] / walls['kalker_cubic']:.2f}")


if __name__ == "__main__":
    main()
