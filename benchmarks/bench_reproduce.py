"""The whole paper's wall time and where it goes, optionally side by side with another tree.

Runs ``railcosim reproduce --workers N --out DIR -q`` of this tree (and of
``--baseline TREE``, its own ``.venv`` and ``build/fmus``, one after the other,
alternating with ``--repeat``), each into a new folder, and prints per
invocation: the command's wall time, the load average before and after, the
batch's wall time (``reproduce.json``), the time outside it (the command minus
the batch: Python start, scenario checks, the report), then from the run folders
the sum of the runs' task times split into stepping (``summary.json``
``wall_time_s``) and the rest (scenario, FMU set-up, result files and plots), and
the stability analysis's computing time. Finally every run's summary and the
stability results of the trees are compared leaf by leaf (must be identical).

    .venv/bin/python benchmarks/bench_reproduce.py --baseline ../base [--repeat 2]
    .venv/bin/python benchmarks/bench_reproduce.py --keep /tmp/paper  # this tree only

Absolute times on a shared machine move with its load: compare the trees within
one invocation of this script, with the load averages it prints.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from compare_summaries import compare_folders  # noqa: E402


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def run_paper(tree: Path, out: Path, workers: int) -> dict:
    """One ``railcosim reproduce`` of ``tree`` into ``out``; its timings."""
    exe = tree / ".venv" / "bin" / "railcosim"
    before = load()
    t0 = time.perf_counter()
    proc = subprocess.run([str(exe), "reproduce", "--workers", str(workers), "--out", str(out),
                           "-q"], cwd=tree, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{tree}: reproduce exited {proc.returncode}:\n{proc.stderr[-2000:]}")
    return {"tree": str(tree), "wall_s": wall, "load_before": before, "load_after": load(),
            **breakdown(out)}


def breakdown(out: Path) -> dict:
    """Where a finished reproduction's time went, from its files."""
    meta = json.loads((out / "reproduce.json").read_text())
    task = step = 0.0
    runs = 0
    for d in sorted((out / "runs").iterdir()):
        try:
            rec = json.loads((d / "run.json").read_text())
            summ = json.loads((d / "summary.json").read_text())
        except (OSError, ValueError):
            continue
        runs += 1
        task += float(rec.get("wall_time_s") or 0.0)
        step += float(summ.get("wall_time_s") or 0.0)
    try:
        stab = json.loads((out / "stability_vehicles.json").read_text())["wall_time_s"]
    except (OSError, ValueError, KeyError):
        stab = float("nan")
    return {"batch_s": meta["elapsed_s"], "runs": runs, "task_sum_s": task,
            "stepping_sum_s": step, "stability_s": stab}


def show(r: dict) -> None:
    outside = r["wall_s"] - r["batch_s"]
    print(f"  {r['tree']}: {r['wall_s']:.1f} s wall (load {r['load_before']} -> "
          f"{r['load_after']}); batch {r['batch_s']:.1f} s, outside it {outside:.1f} s; "
          f"{r['runs']} runs: tasks {r['task_sum_s']:.1f} s = stepping "
          f"{r['stepping_sum_s']:.1f} s + rest {r['task_sum_s'] - r['stepping_sum_s']:.1f} s; "
          f"stability {r['stability_s']:.1f} s of computing", flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", type=Path, help="another tree (its .venv and build/fmus)")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--keep", type=Path, help="write the output folders here (kept)")
    args = ap.parse_args(argv)
    trees = [HERE] + ([args.baseline.resolve()] if args.baseline else [])
    root = Path(args.keep or tempfile.mkdtemp(prefix="bench_reproduce."))
    results: dict[str, list[dict]] = {str(t): [] for t in trees}
    last: dict[str, Path] = {}
    try:
        for i in range(args.repeat):
            for k, tree in enumerate(trees):
                out = root / f"{'this' if k == 0 else 'baseline'}{i}"
                shutil.rmtree(out, ignore_errors=True)
                r = run_paper(tree, out, args.workers)
                results[str(tree)].append(r)
                last[str(tree)] = out
                show(r)
        print("medians:")
        med = {t: statistics.median(r["wall_s"] for r in rs) for t, rs in results.items()}
        for t, m in med.items():
            print(f"  {t}: {m:.1f} s")
        if args.baseline:
            print(f"  baseline / this tree: {med[str(trees[1])] / med[str(trees[0])]:.2f}x")
            status = compare_folders(last[str(trees[0])], last[str(trees[1])], 0.0)
        else:
            status = 0
    finally:
        if args.keep is None:
            shutil.rmtree(root, ignore_errors=True)
    return status


if __name__ == "__main__":
    sys.exit(main())
