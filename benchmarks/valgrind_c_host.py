"""The C host (tests/host/fmu_host.c) under valgrind: invalid reads/writes, at exit and before.

    python benchmarks/valgrind_c_host.py [--fmus build/fmus] [--only Track] [--steps 100]

Runs ``valgrind --leak-check=no`` with ``PYTHONMALLOC=malloc`` (so CPython's
allocations are checked one by one) on the C host with each FMU, then counts the
"Invalid read" / "Invalid write" / "Invalid free" reports, split by whether the
reporting stack runs inside the process's exit (``exit``, ``__run_exit_handlers``,
``_dl_fini``). CPython's known "uninitialised value" reports (its integer and GC
code under valgrind without the CPython suppressions) are counted separately.
Takes minutes per FMU.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "host"))
import c_host  # noqa: E402

_EXIT_FRAMES = ("__run_exit_handlers", "_dl_fini", " exit (")
_INVALID = re.compile(r"^==\d+== (Invalid (read|write|free)[^\n]*)$", re.M)


def summarize(log: str) -> dict[str, object]:
    """Counts of the reports in a valgrind log (blocks split at blank report lines)."""
    blocks = re.split(r"^==\d+== \n", log, flags=re.M)
    at_exit, before, where = 0, 0, []
    for block in blocks:
        m = _INVALID.search(block)
        if not m:
            continue
        if any(f in block for f in _EXIT_FRAMES):
            at_exit += 1
        else:
            before += 1
        frame = re.search(r"^==\d+==    at 0x[0-9A-F]+: ([^\n]+)$", block, re.M)
        where.append(f"{m.group(1)} at {frame.group(1) if frame else '?'}"
                     + (" [exit]" if any(f in block for f in _EXIT_FRAMES) else ""))
    summary = re.search(r"ERROR SUMMARY: (\d+) errors from (\d+) contexts", log)
    return {"invalid_at_exit": at_exit, "invalid_before_exit": before,
            "uninitialised": log.count("uninitialised value"),
            "error_summary": summary.group(0) if summary else "no summary", "where": where}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fmus", type=Path, default=REPO / "build" / "fmus")
    ap.add_argument("--only", default="Track")
    ap.add_argument("--steps", type=int, default=100)
    args = ap.parse_args()
    why = c_host.supported()
    if why:
        print(f"skipped: {why}")
        return 0
    with tempfile.TemporaryDirectory(prefix="railcosim_valgrind_") as tmp:
        exe = c_host.compile_host(Path(tmp))
        for ident in [s.strip() for s in args.only.split(",") if s.strip()]:
            folder, mid, guid = c_host.unpack(args.fmus / f"{ident}.fmu", Path(tmp) / ident)
            log = Path(tmp) / f"{ident}.valgrind.txt"
            env = dict(c_host.empty_env(), PYTHONMALLOC="malloc")  # no preload, no PYTHONPATH
            proc = c_host.run_host(exe, folder, mid, guid, args.steps, env=env, timeout=7200,
                                   wrapper=["valgrind", "--leak-check=no",
                                            f"--log-file={log}"])
            s = summarize(log.read_text(errors="replace"))
            runtime = ("railcosim runtime" if c_host.carries_railcosim_runtime(folder, mid)
                       else "pythonfmu binary")
            print(f"{ident} ({runtime}): exit code {proc.returncode}; invalid read/write/free "
                  f"at exit {s['invalid_at_exit']}, before exit {s['invalid_before_exit']}; "
                  f"{s['error_summary']}")
            for w in s["where"]:
                print(f"    {w}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
