"""Count aborts of cold-cache runs of the FMUs in three hosts (takes minutes).

    python benchmarks/crash_counter.py [--fmus build/fmus] [--python PY] [--runs 30]
                                       [--hosts cli,script,c] [--t-end 0.2] [--preload]

Each run gets a new folder holding copies of the FMUs (so every unpack folder is
new, and numba's cache beside it cold) and a new, empty per-user kernel cache
(``RAILCOSIM_CACHE_DIR``); then one host runs and exits *normally*:

``cli``     ``railcosim run`` of the demo scenario (conventional truck, new AAR
            profile) with ``run.t_end`` shortened, through typer's ``app()`` (so a
            CLI that ends with ``os._exit`` is measured without it);
``script``  a plain Python script: ``run_scenario`` of the same scenario (fmpy);
``c``       the C host of tests/host/fmu_host.c (no Python of its own) on
            Track, WheelRail and Vehicle, 100 steps each, every Real output read
            after the last step (a non-finite one is exit 5), in the empty
            environment of ``env -i PATH=/usr/bin:/bin`` and nothing else (its
            kernel cache the per-user default): no preload, no ``PYTHONPATH``;
            ``--preload`` takes the older route (libpython loaded with
            ``RTLD_GLOBAL`` first, the environment's site-packages on ``PYTHONPATH``).

A run *aborts* when the host dies by a signal (SIGABRT from glibc's heap checks,
SIGSEGV) or its output shows a heap-corruption message; any other non-zero exit
is counted as a failure. A background kernel compile started by a cold run (the
railcosim runtime's, ``runtime/kernel_cache.py``; it runs in the run's cache
folder) is stopped after the run so that runs do not pile up. ``--python``
selects the environment (e.g. a checkout of main: ``--python
../main/.venv/bin/python --fmus ../main/build/fmus``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "host"))
import c_host  # noqa: E402

SCENARIO = REPO / "scenarios" / "paper" / "conventional_new_aar.toml"
HEAP_MESSAGES = ("corrupted", "double free", "free(): invalid", "malloc(): ", "Segmentation")
C_HOST_FMUS = ("Track", "WheelRail", "Vehicle")

_CLI = "from railcosim.orchestrator.cli import app; app()"
_SCRIPT = """
import sys
from railcosim.orchestrator.study.runner import run_scenario
from railcosim.orchestrator.study.scenario import load_scenario
sc = load_scenario(sys.argv[1], {"run.t_end": sys.argv[2] + " s"})
result = run_scenario(sc)
print("script done")
"""


def _python_paths(python: str) -> dict[str, str]:
    """site-packages and libpython of ``python`` (for the C host's environment)."""
    code = ("import json, sysconfig as s; p = s.get_paths(); print(json.dumps({"
            "'purelib': p['purelib'], 'platlib': p['platlib'], 'libdir': s.get_config_var("
            "'LIBDIR'), 'soname': s.get_config_var('INSTSONAME')}))")
    return json.loads(subprocess.run([python, "-c", code], capture_output=True, text=True,
                                     check=True).stdout)


def _stop_warm_ups(work: Path) -> None:
    """Stop the background kernel compiles a run started: the processes whose working
    folder is inside this run's folder (a warm-up runs in its cache folder)."""
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if Path(os.readlink(proc / "cwd")).is_relative_to(work):
                os.killpg(int(proc.name), signal.SIGKILL)  # a warm-up leads its own session
        except (OSError, ValueError):
            pass


def _classify(proc: subprocess.CompletedProcess) -> str:
    text = (proc.stdout or "") + (proc.stderr or "")
    if proc.returncode < 0 or any(m in text for m in HEAP_MESSAGES):
        return "abort"
    return "ok" if proc.returncode == 0 else "fail"


def _c_host_runs(exe: Path, work: Path, paths: dict[str, str],
                 preload: bool) -> list[subprocess.CompletedProcess]:
    """The C host on each of :data:`C_HOST_FMUS` (copies in ``work``), 100 steps, its
    Real outputs read after the last step (exit 5 if one is not finite). By default in
    the empty environment of ``env -i PATH=/usr/bin:/bin`` and nothing else (so the
    kernel cache is the per-user default, not the run's), no libpython preloaded and
    no ``PYTHONPATH`` (the FMUs load libpython themselves); ``preload``: the older
    route, libpython loaded with ``RTLD_GLOBAL`` first, the environment's
    site-packages on ``PYTHONPATH`` and the run's cold kernel cache."""
    env = c_host.empty_env()
    lib = []
    if preload:
        env["RAILCOSIM_CACHE_DIR"] = str(work / "cache")
        env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys([paths["purelib"],
                                                           paths["platlib"]]))
        lib = [str(Path(paths["libdir"]) / paths["soname"])]
    procs = []
    for ident in C_HOST_FMUS:
        folder, mid, guid = c_host.unpack(work / "build" / "fmus" / f"{ident}.fmu",
                                          work / f"unpacked_{ident}")
        outputs = ",".join(map(str, c_host.real_outputs(folder)))
        procs.append(subprocess.run([str(exe), str(folder), mid, guid, "100", "-o", outputs,
                                     *lib], capture_output=True, text=True, env=env,
                                    timeout=1800))
    return procs


def one_run(host: str, python: str, fmus: Path, t_end: float, exe: Path | None,
            paths: dict[str, str], preload: bool = False) -> tuple[str, float, str]:
    """One cold-cache run; returns (outcome, seconds, last output)."""
    with tempfile.TemporaryDirectory(prefix="railcosim_crash_", ignore_cleanup_errors=True) as tmp:
        work = Path(tmp)
        (work / "build" / "fmus").mkdir(parents=True)
        for f in fmus.glob("*.fmu"):
            shutil.copy(f, work / "build" / "fmus" / f.name)
        env = {k: v for k, v in os.environ.items()
               if k not in ("RAILCOSIM_JIT", "XDG_CACHE_HOME", "PYTHONHOME")}
        env["RAILCOSIM_CACHE_DIR"] = str(work / "cache")
        t0 = time.perf_counter()
        procs = []
        if host == "cli":
            procs.append(subprocess.run(
                [python, "-c", _CLI, "run", str(SCENARIO), "--out", str(work / "out"),
                 "--set", f"run.t_end={t_end} s", "--quiet", "--no-plots"],
                capture_output=True, text=True, env=env, cwd=work, timeout=1800))
        elif host == "script":
            procs.append(subprocess.run([python, "-c", _SCRIPT, str(SCENARIO), str(t_end)],
                                        capture_output=True, text=True, env=env, cwd=work,
                                        timeout=1800))
        else:
            assert exe is not None
            procs += _c_host_runs(exe, work, paths, preload)
        seconds = time.perf_counter() - t0
        _stop_warm_ups(work)
    outcomes = [_classify(p) for p in procs]
    worst = "abort" if "abort" in outcomes else ("fail" if "fail" in outcomes else "ok")
    bad = next((p for p, o in zip(procs, outcomes, strict=True) if o != "ok"), procs[-1])
    tail = ((bad.stderr or "") + (bad.stdout or ""))[-300:].replace("\n", " | ")
    return worst, seconds, tail


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fmus", type=Path, default=REPO / "build" / "fmus")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--hosts", default="cli,script,c")
    ap.add_argument("--t-end", type=float, default=0.2)
    ap.add_argument("--preload", action="store_true",
                    help="c host: preload libpython and set PYTHONPATH (the older route)")
    args = ap.parse_args()
    hosts = [h.strip() for h in args.hosts.split(",") if h.strip()]
    unknown = set(hosts) - {"cli", "script", "c"}
    if unknown:
        ap.error(f"unknown host(s) {sorted(unknown)}; allowed: cli, script, c")
    paths = _python_paths(args.python)
    exe = None
    with tempfile.TemporaryDirectory(prefix="railcosim_crash_host_") as tmp:
        if "c" in hosts:
            why = c_host.supported()
            if why:
                print(f"c host skipped: {why}")
                hosts.remove("c")
            else:
                exe = c_host.compile_host(Path(tmp))
        print(f"FMUs {args.fmus.resolve()}, Python {args.python}, {args.runs} cold-cache runs "
              f"per host, t_end = {args.t_end} s")
        for host in hosts:
            counts = {"ok": 0, "abort": 0, "fail": 0}
            times = []
            for i in range(args.runs):
                outcome, seconds, tail = one_run(host, args.python, args.fmus.resolve(),
                                                 args.t_end, exe, paths, args.preload)
                counts[outcome] += 1
                times.append(seconds)
                if outcome != "ok":
                    print(f"  {host} run {i + 1}: {outcome}: {tail}", flush=True)
            times.sort()
            print(f"{host:7s} aborts {counts['abort']:3d} / {args.runs}, other failures "
                  f"{counts['fail']}, median {times[len(times) // 2]:.1f} s per run",
                  flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
