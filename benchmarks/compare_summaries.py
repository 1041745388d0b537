"""Compare every numeric leaf of two ``summary.json`` files (relative difference).

The wall time and real-time factor are left out (they measure the machine). Prints
the largest relative difference and the leaves above ``--rtol``; exit 1 if any is.

    .venv/bin/python benchmarks/compare_summaries.py A/summary.json B/summary.json [--rtol 1e-9]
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--rtol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    rows, only = differences(json.loads(args.a.read_text()), json.loads(args.b.read_text()))
    worst = rows[0] if rows else ("", 0.0, 0.0, 0.0)
    print(f"{len(rows)} numeric leaves compared; largest relative difference "
          f"{worst[3]:.3g} ({worst[0]})")
    bad = [r for r in rows if r[3] > args.rtol]
    for k, x, y, rel in bad[:20]:
        print(f"  {k}: {x!r} vs {y!r} (relative {rel:.3g})")
    for k in only:
        print(f"  only in one: {k}")
    return 1 if bad or only else 0


if __name__ == "__main__":
    sys.exit(main())
