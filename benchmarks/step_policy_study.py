"""Larger communication steps in tread contact against the reference solver (issue 21 item 5).

For the demo (scenarios/paper/conventional_new_aar.toml, whole run unless
``--t-end``), runs the paper policy with the flange step kept at 0.5 ms and the
tread step set to each of ``--tread-steps`` (the FMUs sub-step inside: the
Vehicle's RK4 at its own ``h_sub``, WheelRail's rails exactly over the held
force), and compares the leading outer wheel's steady and peak lateral force
and steady and peak contact work with the reference solver's
(``railcosim run ... --engine reference``, model.md §4.3). The criterion is 0.5 %
on each of the four.

The runs use the monolithic engine (:mod:`monolithic_engine`),
whose results are bit-identical to the co-simulation master's
(tests/integration/test_monolithic_engine.py), unless ``--engine cosim``.

    .venv/bin/python benchmarks/step_policy_study.py --reference REF/summary.json \\
        [--tread-steps 0.75,1,1.5,2,3] [--engine monolithic|cosim] [--t-end T]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios/paper/conventional_new_aar.toml"
FIGURES = ("lateral_force_steady_N", "lateral_force_peak_N", "work_steady_J_per_m",
           "work_peak_J_per_m")
LIMIT = 0.005  #: the issue's criterion: 0.5 % of the reference on each figure


def run(tread_ms: float, engine: str, t_end: float | None,
        flange_ms: float = 0.5) -> tuple[dict, dict, float]:
    """(leading-outer-wheel figures, steps block, wall time of the stepping [s])."""
    from railcosim.orchestrator.study.scenario import load_scenario

    sc = load_scenario(SCENARIO)
    sc = sc.with_updates(policy="paper", policy_params={"tread_step": tread_ms * 1e-3,
                                                        "flange_step": flange_ms * 1e-3},
                         **({"t_end_s": t_end} if t_end else {}))
    if engine == "cosim":
        from railcosim.orchestrator.study.runner import run_scenario

        res = run_scenario(sc)
    else:
        from monolithic_engine import run_monolithic_scenario

        res = run_monolithic_scenario(sc)
    if res.error:
        raise SystemExit(f"tread step {tread_ms} ms: {res.error}")
    s = res.summary
    return {k: s["leading_outer_wheel"][k] for k in FIGURES}, s["steps"], res.stats.wall_time_s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reference", type=Path, required=True,
                    help="summary.json of `railcosim run <demo> --engine reference`")
    ap.add_argument("--runs", type=Path, help="a JSON file: runs found there are not run "
                    "again, new runs are added (figures, steps, wall time per tread step)")
    ap.add_argument("--tread-steps", default="0.75,1,1.5,2,3", help="[ms], comma-separated")
    ap.add_argument("--engine", choices=("monolithic", "cosim"), default="monolithic")
    ap.add_argument("--flange-step", type=float, default=0.5, help="[ms] (default 0.5)")
    ap.add_argument("--t-end", type=float, help="shorten the run [s] (default: the demo's)")
    args = ap.parse_args(argv)
    ref = json.loads(args.reference.read_text())
    rlead = ref["leading_outer_wheel"]
    if args.t_end and abs(ref["t_end_s"] - args.t_end) > 1e-9:
        raise SystemExit(f"{args.reference}: t_end {ref['t_end_s']} s, not --t-end {args.t_end}")
    print(f"demo {SCENARIO.name}, engine {args.engine}, flange step {args.flange_step:g} ms; "
          "load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    print("reference: " + ", ".join(f"{k} {rlead[k]:.6g}" for k in FIGURES))
    print(f"{'tread [ms]':>10s} {'steps':>6s} {'rej':>4s} {'wall [s]':>8s} "
          + " ".join(f"{k[:22]:>24s}" for k in FIGURES) + "  within 0.5 %")
    saved = json.loads(args.runs.read_text()) if args.runs and args.runs.is_file() else {}
    for tread in (float(x) for x in args.tread_steps.split(",")):
        t0 = time.perf_counter()
        key = f"{args.engine} {tread:g} {args.t_end or ''}" + (
            f" flange {args.flange_step:g}" if args.flange_step != 0.5 else "")
        if key not in saved:
            saved[key] = run(tread, args.engine, args.t_end, args.flange_step)
            if args.runs:
                args.runs.write_text(json.dumps(saved, indent=1))
        figs, steps, wall = saved[key]
        rel = {k: (figs[k] - rlead[k]) / abs(rlead[k]) for k in FIGURES}
        ok = all(abs(r) <= LIMIT for r in rel.values())
        print(f"{tread:10.3g} {steps['accepted']:6d} {steps['rejected']:4d} {wall:8.1f} "
              + " ".join(f"{figs[k]:12.6g} {100 * rel[k]:+8.3f}% " for k in FIGURES)
              + f"  {'yes' if ok else 'NO'}  ({time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
