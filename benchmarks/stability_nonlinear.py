"""Nonlinear critical speed of a paper vehicle on tangent track (model.md §5.8).

Constant-speed runs of the reference model from a lateral disturbance of every
wheelset (``analysis/stability_nonlinear.py``); prints the peak wheelset
lateral displacement per 0.5 s window and whether the motion is sustained.

Run: ``.venv/bin/python benchmarks/stability_nonlinear.py conventional_new_aar 55 60 65
[--t-end 3] [--y0-mm 5]``
"""

from __future__ import annotations

import argparse
import time

from railcosim.analysis.stability_nonlinear import response
from railcosim.orchestrator.engines.reference_system import model_inputs
from railcosim.orchestrator.study.locations import paper_dir
from railcosim.orchestrator.study.runner import build_system
from railcosim.orchestrator.study.scenario import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("vehicle", help="paper scenario name, e.g. conventional_new_aar")
    ap.add_argument("speeds", nargs="+", type=float, help="speeds [m/s]")
    ap.add_argument("--t-end", type=float, default=3.0)
    ap.add_argument("--y0-mm", type=float, default=5.0)
    args = ap.parse_args()
    system = model_inputs(build_system(load_scenario(paper_dir() / f"{args.vehicle}.toml")))
    for V in args.speeds:
        t0 = time.perf_counter()
        r = response(system, V, y0=args.y0_mm * 1e-3, t_end=args.t_end)
        state = ("diverged: " + r.diverged) if r.diverged else (
            "sustained" if r.limit_cycle else "decays")
        print(f"{V:6.2f} m/s  {state}; peak |y_ws| per 0.5 s [mm]: "
              + " ".join(f"{p * 1e3:.2f}" for p in r.window_peaks)
              + f"  ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
