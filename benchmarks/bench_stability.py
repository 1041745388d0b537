"""One paper vehicle's linear stability as ``railcosim reproduce`` runs it (20..250 mph,
24 speeds, the report's damper reading), timed in this tree and optionally in another.

Each tree's own ``.venv`` runs, in a fresh process, ``run_stability`` twice: the first
call pays numba's load of the compiled contact from its on-disk cache (or, with
``--cold``, a new empty ``NUMBA_CACHE_DIR``: the compile a freshly built tree pays
once), the second is the analysis alone. Printed per tree: wall and CPU seconds of
both calls, the load average before, and the critical speed and frequency (the trees
must agree exactly). Trees alternate with ``--repeat``; compare them within one
invocation, with the load averages it prints.

    .venv/bin/python benchmarks/bench_stability.py --baseline ../base [--cold] [--repeat 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]

#: run inside a tree's .venv; the imports exist in every tree since cb9fa42
_CHILD = """
import json, sys, time
from railcosim.orchestrator.report.stability_section import READING
from railcosim.orchestrator.study import reproduce
from railcosim.orchestrator.study.scenario import load_scenario
from railcosim.orchestrator.study.stability_run import parse_speed_range, run_stability, speed_grid
grid = speed_grid(*parse_speed_range("20..250 mph"), 24)
sc = load_scenario(reproduce.paper_dir() / (sys.argv[1] + ".toml"))
out = {}
for call in ("first", "second"):
    c0, t0 = time.process_time(), time.perf_counter()
    scan = run_stability(sc, grid, readings=(READING,)).scans[READING]
    out[call] = (time.perf_counter() - t0, time.process_time() - c0)
m = scan.critical_mode
out["critical_speed_m_s"] = scan.critical_speed
out["frequency_Hz"] = None if m is None else m.frequency_Hz
print(json.dumps(out))
"""


def measure(tree: Path, vehicle: str, cold: bool) -> dict:
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="numba-cold-") as cache:
        if cold:
            env["NUMBA_CACHE_DIR"] = cache
        load = " ".join(f"{x:.2f}" for x in os.getloadavg())
        proc = subprocess.run([str(tree / ".venv" / "bin" / "python"), "-c", _CHILD, vehicle],
                              cwd=tree, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{tree}: exited {proc.returncode}:\n{proc.stderr[-2000:]}")
    return {"tree": str(tree), "load_before": load, **json.loads(proc.stdout.splitlines()[-1])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, help="another checkout with its own .venv")
    ap.add_argument("--vehicle", default="conventional_new_aar", help="a paper scenario's stem")
    ap.add_argument("--cold", action="store_true", help="an empty numba cache per process")
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    trees = [HERE] + ([args.baseline.resolve()] if args.baseline else [])
    print(f"{args.vehicle}, {'cold' if args.cold else 'warm'} numba cache")
    print("| tree | load before | 1st call wall / CPU s | 2nd call wall / CPU s | v_crit m/s "
          "| f Hz |")
    print("|---|---|---|---|---|---|")
    results = []
    for _ in range(args.repeat):
        for tree in trees:
            r = measure(tree, args.vehicle, args.cold)
            results.append(r)
            print(f"| {r['tree']} | {r['load_before']} | {r['first'][0]:.2f} / {r['first'][1]:.2f}"
                  f" | {r['second'][0]:.2f} / {r['second'][1]:.2f} | {r['critical_speed_m_s']!r}"
                  f" | {r['frequency_Hz']!r} |")
    same = len({(r["critical_speed_m_s"], r["frequency_Hz"]) for r in results}) == 1
    print("results identical in every tree" if same else "RESULTS DIFFER between trees")


if __name__ == "__main__":
    main()
