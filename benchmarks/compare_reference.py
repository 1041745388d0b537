"""Co-simulation against the in-process reference solver (model.md §4.3).

Runs one scenario (default: the demo, first ``--t-end`` seconds) with the
co-simulation master at several step policies and with the reference solver,
and prints the first two-point contact time of each wheelset, the peak and final
leading-outer-wheel lateral force and work, and their differences from the
reference.

    .venv/bin/python benchmarks/compare_reference.py [--t-end 2.0] [--scenario FILE]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from railcosim.analysis.reference_solver import ReferenceParams, run_reference
from railcosim.orchestrator.cosim.step_policies import make_policy
from railcosim.orchestrator.engines.reference_system import model_inputs
from railcosim.orchestrator.study.runner import build_system, run_scenario
from railcosim.orchestrator.study.scenario import load_scenario


def figures(cols: dict, outer: str, changes: list[tuple[float, int]]) -> dict[str, float]:
    y = np.asarray(cols[f"wheelrail.Y_{outer}[1]"])
    w = np.asarray(cols[f"wheelrail.W_{outer}[1]"])
    out = {"Y_peak_N": float(np.max(np.abs(y))), "Y_end_N": float(y[-1]),
           "W_peak_J_m": float(np.max(np.abs(w))), "W_end_J_m": float(w[-1])}
    for i in range(1, 5):  # located switch instants, not samples
        hit = [tc for tc, ws in changes if ws == i]
        out[f"t2pt_ws{i}_s"] = hit[0] if hit else float("nan")
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="scenarios/paper/conventional_new_aar.toml")
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--ref-step", type=float, default=2.5e-4)
    args = ap.parse_args()
    sc = load_scenario(args.scenario, {"run.t_end": f"{args.t_end} s", "output.decimation": "1"})
    outer = "R" if sc.track.hand == "left" else "L"
    rows = {}
    t0 = time.perf_counter()
    ref = run_reference(model_inputs(build_system(sc)), args.t_end, ReferenceParams(h=args.ref_step,
                                                                      record_every=1))
    rows["reference"] = (figures(ref.columns, outer, [(c[0], c[1]) for c in ref.mode_changes]),
                         time.perf_counter() - t0)
    for label, policy in (("paper 0.75/0.5 ms", make_policy("paper", {})),
                          ("fixed 0.25 ms", make_policy("fixed", {"step_s": 2.5e-4})),
                          ("fixed 0.125 ms", make_policy("fixed", {"step_s": 1.25e-4}))):
        t0 = time.perf_counter()
        res = run_scenario(sc, policy=policy)
        cols = {k: np.asarray(v) for k, v in res.columns.items()}
        changes = [(m.t_s, m.wheelset) for m in res.stats.mode_changes]
        rows[label] = (figures(cols, outer, changes), time.perf_counter() - t0)
    ref_fig = rows["reference"][0]
    keys = list(ref_fig)
    print(f"{'run':22s} {'wall s':>8s} " + " ".join(f"{k:>14s}" for k in keys))
    for label, (fig, wall) in rows.items():
        print(f"{label:22s} {wall:8.1f} " + " ".join(f"{fig[k]:14.8g}" for k in keys))
    print("relative difference from the reference (times: absolute, s):")
    for label, (fig, _) in rows.items():
        if label == "reference":
            continue
        diffs = [(fig[k] - ref_fig[k]) if k.startswith("t2pt")
                 else (fig[k] - ref_fig[k]) / ref_fig[k] for k in keys]
        print(f"{label:22s} {'':8s} " + " ".join(f"{d:14.3e}" for d in diffs))


if __name__ == "__main__":
    main()
