"""Cold start of each FMU in a host that unpacks into a new folder every run (fmpy).

    python benchmarks/cold_start.py [--fmus build/fmus] [--python PY] [--stop-time 1]

Each measurement is one new process running ``fmpy.simulate_fmu(FMU,
stop_time=1)`` (fmpy unpacks into a new temporary folder each time), wall time
of the whole process. Per FMU, in one fresh per-user kernel cache
(``RAILCOSIM_CACHE_DIR``):

``numpy``     ``RAILCOSIM_JIT=0``: the numpy path, the baseline;
``first``     cache cold, default settings: the first run on a machine;
``second``    after the first run's background compile ended: a new unpack
              folder, kernels loaded from the cache; target at most 1.3 x numpy;
``compile``   cache cold and ``RAILCOSIM_JIT=1``: the kernels compiled inside the
              run (what every run paid before the per-user cache);

plus the background compile's own time (written by the warm-up). With FMUs
built before the per-user cache existed (``--fmus ../main/build/fmus``) the
default run is what every host paid.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
_RUN = "import sys, fmpy; fmpy.simulate_fmu(sys.argv[1], stop_time=float(sys.argv[2]))"


def _run(python: str, fmu: Path, stop: float, env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run([python, "-c", _RUN, str(fmu), str(stop)], capture_output=True,
                          text=True, env=env, timeout=1800)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{fmu.name}: fmpy failed ({proc.returncode}):\n{proc.stderr[-1500:]}")
    return seconds


def _wait_ready(cache: Path, timeout: float = 900.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready = list(cache.glob("*/.kernels-ready"))
        locks = list(cache.glob("*/.warming.lock"))
        if ready and not locks:
            return ready[0].read_text().strip()
        if not ready and not locks and time.monotonic() > deadline - timeout + 5:
            return "no background compile (no kernels, or no cache)"
        time.sleep(0.5)
    return "background compile did not finish"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fmus", type=Path, default=REPO / "build" / "fmus")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--stop-time", type=float, default=1.0)
    ap.add_argument("--only", default="WheelRail,Vehicle,Track")
    args = ap.parse_args()
    base = {k: v for k, v in os.environ.items()
            if k not in ("RAILCOSIM_JIT", "RAILCOSIM_CACHE_DIR", "XDG_CACHE_HOME")}
    print(f"FMUs {args.fmus.resolve()}, Python {args.python}, fmpy.simulate_fmu stop_time = "
          f"{args.stop_time} s, wall time of a new process per run")
    print(f"{'FMU':11s} {'numpy':>7s} {'first':>7s} {'second':>7s} {'compile':>8s}  "
          "second/numpy  background compile")
    for ident in [s.strip() for s in args.only.split(",") if s.strip()]:
        fmu = args.fmus.resolve() / f"{ident}.fmu"
        with tempfile.TemporaryDirectory(prefix="railcosim_cold_") as tmp:
            cache = Path(tmp) / "cache"
            env = dict(base, RAILCOSIM_CACHE_DIR=str(cache))
            numpy_s = _run(args.python, fmu, args.stop_time, dict(env, RAILCOSIM_JIT="0"))
            first = _run(args.python, fmu, args.stop_time, env)
            background = _wait_ready(cache)
            second = _run(args.python, fmu, args.stop_time, env)
            cold = dict(base, RAILCOSIM_CACHE_DIR=str(Path(tmp) / "cache2"), RAILCOSIM_JIT="1")
            compile_s = _run(args.python, fmu, args.stop_time, cold)
        print(f"{ident:11s} {numpy_s:6.2f}s {first:6.2f}s {second:6.2f}s {compile_s:7.2f}s  "
              f"{second / numpy_s:12.2f}  {background}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
