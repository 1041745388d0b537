"""Compare every numeric leaf of two ``summary.json`` files (relative difference).

The wall time and real-time factor are left out (they measure the machine). Prints
the largest relative difference and the leaves above ``--rtol``; exit 1 if any is.

    .venv/bin/python benchmarks/compare_summaries.py A/summary.json B/summary.json [--rtol 1e-9]

Given two ``railcosim reproduce`` output folders it compares every run's
``runs/<id>/summary.json`` and ``stability_vehicles.json`` (a run or file only one
folder has is a difference):

    .venv/bin/python benchmarks/compare_summaries.py OUT_A OUT_B
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

#: leaves that measure the machine, not the model
MACHINE_KEYS = ("wall_time_s", "real_time_factor")


def numeric_leaves(node: Any, path: str = "") -> Iterator[tuple[str, float]]:
    """(path, value) of every int or float leaf (booleans excluded)."""
    if isinstance(node, dict):
        for k, v in node.items():
            if k not in MACHINE_KEYS:
                yield from numeric_leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from numeric_leaves(v, f"{path}[{i}]")
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield path, float(node)


def differences(a: Any, b: Any) -> tuple[list[tuple[str, float, float, float]], list[str]]:
    """Per shared numeric leaf (path, a, b, relative difference); the leaves only one has."""
    la, lb = dict(numeric_leaves(a)), dict(numeric_leaves(b))
    rows = []
    for k in la.keys() & lb.keys():
        x, y = la[k], lb[k]
        scale = max(abs(x), abs(y))
        rel = 0.0 if x == y else (abs(x - y) / scale if scale > 0 and math.isfinite(scale)
                                  else math.inf)
        rows.append((k, x, y, rel))
    return sorted(rows, key=lambda r: -r[3]), sorted(la.keys() ^ lb.keys())


def study_files(out: Path) -> dict[str, Path]:
    """The JSON results of a ``railcosim reproduce`` folder, by name relative to it."""
    files = {p.relative_to(out).as_posix(): p for p in sorted(out.glob("runs/*/summary.json"))}
    if (out / "stability_vehicles.json").is_file():
        files["stability_vehicles.json"] = out / "stability_vehicles.json"
    return files


def compare_folders(a: Path, b: Path, rtol: float) -> int:
    fa, fb = study_files(a), study_files(b)
    status = 0
    for name in sorted(fa.keys() ^ fb.keys()):
        print(f"{name}: only in {a if name in fa else b}")
        status = 1
    for name in sorted(fa.keys() & fb.keys()):
        print(f"{name}: ", end="")
        status |= compare(fa[name], fb[name], rtol)
    print(f"{len(fa.keys() & fb.keys())} file(s) compared: "
          + ("all within rtol" if status == 0 else "DIFFERENCES above"))
    return status


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--rtol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    if args.a.is_dir() and args.b.is_dir():
        return compare_folders(args.a, args.b, args.rtol)
    return compare(args.a, args.b, args.rtol)


def compare(a: Path, b: Path, rtol: float) -> int:
    """Print the comparison of two JSON files; 1 if a leaf differs by more than ``rtol``."""
    rows, only = differences(json.loads(a.read_text()), json.loads(b.read_text()))
    worst = rows[0] if rows else ("", 0.0, 0.0, 0.0)
    print(f"{len(rows)} numeric leaves compared; largest relative difference "
          f"{worst[3]:.3g} ({worst[0]})")
    bad = [r for r in rows if r[3] > rtol]
    for k, x, y, rel in bad[:20]:
        print(f"  {k}: {x!r} vs {y!r} (relative {rel:.3g})")
    for k in only:
        print(f"  only in one: {k}")
    return 1 if bad or only else 0


if __name__ == "__main__":
    sys.exit(main())
