"""Critical speeds of the six paper vehicles on tangent track, and of Table 1's open readings.

Linear stability (model.md §5): linear creep, both readings of the yaw friction
damper, 20 to 250 mph, the parameter sets as built (the self-steered new AAR
interaxle bending stiffness read as 1.00e3 ft·lb/rad, docs/calibration.md).
``--readings`` adds the readings the calibration left open: that stiffness as
printed (1.00e6) and the primary longitudinal stiffness per wheelset (k_px x0.5,
all six, the self-steered new AAR truck with either bending stiffness).

Run: ``.venv/bin/python benchmarks/stability_vehicles.py [--readings] [--n-speeds 24]``
"""

from __future__ import annotations

import argparse
import time

from railcosim.analysis.stability import DAMPER_READINGS
from railcosim.orchestrator.study.locations import paper_dir
from railcosim.orchestrator.study.scenario import load_scenario
from railcosim.orchestrator.study.stability_run import MPH, run_stability, speed_grid

FT_LB_PER_RAD = 1.3558179483314004  #: N·m/rad per ft·lb/rad
VEHICLES = ("conventional_new_aar", "self_steered_new_aar", "forced_steered_new_aar",
            "conventional_heumann", "self_steered_heumann", "forced_steered_heumann")


def _cell(scan) -> str:
    if scan.critical_speed is not None:
        return (f"{scan.critical_speed:6.2f} m/s = {scan.critical_speed / MPH:5.1f} mph, "
                f"{scan.critical_mode.frequency_Hz:.2f} Hz")
    return "unstable at 20 mph" if scan.results[0].least_damped.eigenvalue.real > 0 \
        else "stable to 250 mph"


def table(title: str, overrides_of, grid) -> None:
    print(f"\n{title}")
    print(f"| vehicle | {' | '.join(DAMPER_READINGS)} |")
    print("|---|---|---|")
    for name in VEHICLES:
        ov = overrides_of(name)
        if ov is None:
            continue
        sc = load_scenario(paper_dir() / f"{name}.toml")
        run = run_stability(sc, grid, overrides=ov)
        print(f"| {name} | " + " | ".join(_cell(run.scans[r]) for r in DAMPER_READINGS)
              + " |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--readings", action="store_true", help="also the open readings")
    ap.add_argument("--n-speeds", type=int, default=24)
    args = ap.parse_args()
    grid = speed_grid(20 * MPH, 250 * MPH, args.n_speeds)
    wall = time.perf_counter()
    table("as built (self-steered new AAR k_b2 = 1.00e3 ft·lb/rad, k_px per axlebox)",
          lambda name: {}, grid)
    print(f"\nwall {time.perf_counter() - wall:.1f} s (six vehicles, two damper readings, "
          f"{args.n_speeds} speeds)")
    if args.readings:
        from railcosim.fmus.vehicle.parameter_set import load_design

        def kpx_half(name: str) -> dict:
            design, profile = name.split("_", 1)[0], name.split("_", 1)[1]
            design = {"self": "self_steered", "forced": "forced_steered"}.get(design, design)
            profile = profile.replace("steered_", "")
            return {"k_px": 0.5 * load_design(design, profile).k_px}

        printed = {"k_b2": 1.0e6 * FT_LB_PER_RAD}
        table("k_b2 of self-steered new AAR = 1.00e6 ft·lb/rad (as printed)",
              lambda name: printed if name == "self_steered_new_aar" else None, grid)
        table("k_px per wheelset (x0.5 of the per-axlebox value)", kpx_half, grid)
        table("k_px per wheelset and k_b2 of self-steered new AAR = 1.00e6 (as printed)",
              lambda name: {**kpx_half(name), **printed}
              if name == "self_steered_new_aar" else None, grid)
    print(f"\nwall {time.perf_counter() - wall:.1f} s in all")


if __name__ == "__main__":
    main()
