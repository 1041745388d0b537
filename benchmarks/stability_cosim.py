"""Nonlinear critical speed through the co-simulation: the demo vehicle on tangent track
after a single lateral misalignment of both rails (model.md §5).

The industry's check beside the linear analysis (``railcosim stability``): constant-
speed runs of the three FMUs under railcosim's master, on straight track, where
TrackIrregular.fmu carries one half-sine lateral kink of both rails (``--bump-mm``
amplitude, ``--bump-m`` long, starting 10 m ahead of the leading wheelset: a
measured-geometry CSV, so no FMU is changed). The leading wheelset's peak lateral
displacement against its rails per 0.5 s window then decays below the stable
speed and is sustained (a limit cycle, with flange contact) above it. Prints one
line per speed and the bracket of the nonlinear critical speed.

Run: ``.venv/bin/python benchmarks/stability_cosim.py 50 55 60 62.5 65 [--t-end 5]
[--vehicle conventional_new_aar]``
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from railcosim.orchestrator.study.locations import default_fmu_dir, paper_dir
from railcosim.orchestrator.study.runner import run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

TANGENT_M = 30.0  # the leading wheelset's start (the track's tangent length)


def write_bump(path: Path, amplitude_m: float, length_m: float, start_m: float,
               end_m: float) -> None:
    """A measured-geometry CSV: both rails shifted by one half-sine of ``amplitude_m``."""
    s = np.arange(0.0, end_m + 0.25, 0.25)
    bump = np.where((s >= start_m) & (s <= start_m + length_m),
                    amplitude_m * np.sin(math.pi * (s - start_m) / length_m) ** 2, 0.0)
    lines = ["distance [m],alignment_left [mm],alignment_right [mm]"]
    lines += [f"{a:.3f},{b * 1e3:.6f},{b * 1e3:.6f}" for a, b in zip(s, bump, strict=True)]
    path.write_text("\n".join(lines) + "\n")


def run(vehicle: str, speed: float, t_end: float, csv: Path) -> dict:
    sc = load_scenario(paper_dir() / f"{vehicle}.toml", {
        "track.layout": '"tangent"', "track.tangent": f'"{TANGENT_M} m"',
        "vehicle.speed": f'"{speed} m/s"', "run.t_end": f'"{t_end} s"',
        "output.decimation": "4",
        "fmu.track.path": f'"{default_fmu_dir() / "TrackIrregular.fmu"}"',
        "fmu.track.parameters.irregularity_source": '"csv"',
        "fmu.track.parameters.csv_file": f'"{csv}"',
        "fmu.track.parameters.run_in_origin": '"track"',
        "fmu.track.parameters.run_in_length": "0.0",
        "fmu.track.parameters.fade_length": "0.0"})
    res = run_scenario(sc)
    c = res.columns
    # the leading wheelset against its rails (the kink itself moves the track centre)
    t = c["t_s"]
    y = np.abs(c["vehicle.y_ws[1]"] - 0.5 * (c["wheelrail.y_rail_L[1]"]
                                              + c["wheelrail.y_rail_R[1]"]))
    edges = np.arange(0.0, t_end + 1e-9, 0.5)
    peaks = [float(y[(t >= a) & (t < b)].max(initial=0.0)) for a, b in zip(edges[:-1],
                                                                          edges[1:],
                                                                          strict=True)]
    modes = [c for c in res.columns if c.startswith("wheelrail.mode[")]
    flange = any(np.any(res.columns[c] != 0) for c in modes)
    return {"peaks": peaks, "complete": res.complete, "error": res.error, "flange": flange}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("speeds", nargs="+", type=float, help="speeds [m/s]")
    ap.add_argument("--vehicle", default="conventional_new_aar")
    ap.add_argument("--t-end", type=float, default=5.0)
    ap.add_argument("--bump-mm", type=float, default=4.0)
    ap.add_argument("--bump-m", type=float, default=10.0)
    args = ap.parse_args()
    stable, unstable = [], []
    with tempfile.TemporaryDirectory() as tmp:
        csv = Path(tmp) / "bump.csv"
        end = TANGENT_M + max(args.speeds) * args.t_end + 100.0
        write_bump(csv, args.bump_mm * 1e-3, args.bump_m, TANGENT_M + 10.0, end)
        for V in args.speeds:
            t0 = time.perf_counter()
            r = run(args.vehicle, V, args.t_end, csv)
            p = r["peaks"]
            # growth rate of the window peaks over the second half of the run [1/s]:
            # sustained (a growing motion or a limit cycle) unless it decays faster
            # than 0.02 1/s; a slowly decaying motion near the critical speed decays
            half = np.arange(len(p) // 2, len(p))
            rate = float(np.polyfit(0.5 * half, np.log(np.maximum(np.array(p)[half], 1e-9)),
                                    1)[0])
            sustained = rate > -0.02 and p[-1] > 1e-4
            (unstable if sustained or not r["complete"] else stable).append(V)
            state = ("stopped: " + str(r["error"])) if not r["complete"] else (
                "sustained" if sustained else "decays")
            print(f"{V:6.2f} m/s  {state}{' (flange contact)' if r['flange'] else ''}, "
                  f"growth rate {rate:+.3f} 1/s; "
                  "peak |y_ws1 - y_track| per 0.5 s [mm]: " + " ".join(f"{x * 1e3:.2f}" for x in p)
                  + f"  ({time.perf_counter() - t0:.0f} s)", flush=True)
    below = [v for v in stable if unstable and v < min(unstable)]
    if below:
        print(f"nonlinear critical speed of {args.vehicle} through the co-simulation: between "
              f"{max(below):.2f} and {min(unstable):.2f} m/s")


if __name__ == "__main__":
    main()
