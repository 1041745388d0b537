"""Wall time per simulated second, real-time factor and peak memory of every engine.

For the demo scenario (scenarios/paper/conventional_new_aar.toml, shortened to
``--t-end``), each engine runs in its own subprocess (so ``ru_maxrss`` is its own
peak memory):

a      co-simulation with rollback, paper policy (:func:`run_scenario`)
a0     as a with the FMUs on their numpy paths (``RAILCOSIM_JIT=0``: no compiled
       kernels, what a host without numba runs)
b      co-simulation at a fixed 0.5 ms, no rollback (switch locator ``locate=False``),
       ordered transfer
bj     railcosim's master on libcosim's algorithm (Jacobi transfer)
c      reference solver (:func:`run_reference`, default step 0.25 ms)
d      libcosim (libcosimpy, its own C++ master), the same three FMUs, fixed 0.5 ms

Wall time counts the stepping only (not loading the FMUs). Prints the ratios
(a)/(c), (b)/(d) and (a)/(a0), and for (a) where the time goes (cProfile, own time grouped
by FMU / master / FMI layer). The quality columns compare the fixed-step and
Jacobi runs (b, bj, d) with the rollback run: the leading wheelset's position and
outer-wheel rail force at ``t_end``, and the rms step-to-step change of the rail
velocity (jitter; a rail-velocity loop across an FMU boundary, as in the first
cut, made it alternate from step to step).

``--baseline DIR`` runs engine (a) of another checkout (its own ``.venv`` and
built FMUs, e.g. ``git worktree add DIR <commit>`` and ``make build`` there)
side by side with this tree's, alternately, ``--repeat`` times each, and prints
the median wall time per simulated second of both and their ratio, and the FMI
calls per communication step of both (counted in a separate run of each, at
fmpy's ``_call``, through which it makes every FMI call).

    .venv/bin/python benchmarks/bench_engines.py [--t-end 2] [--engines a,b,bj,c,d]
    .venv/bin/python benchmarks/bench_engines.py --engines a --baseline ../base --repeat 3
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios/paper/conventional_new_aar.toml"
ENGINES = ("a", "a0", "b", "bj", "c", "d")
LABEL = {"a": "cosim, rollback, paper policy", "a0": "  same, numpy paths (RAILCOSIM_JIT=0)",
         "b": "cosim, fixed 0.5 ms, no rollback",
         "bj": "  same, Jacobi (libcosim's algorithm)",
         "c": "reference solver (RK4 0.25 ms)", "d": "libcosim, fixed 0.5 ms (Jacobi)"}
H = 0.5e-3


def _scenario(t_end: float):
    from railcosim.orchestrator.study.scenario import load_scenario

    return load_scenario(SCENARIO).with_updates(t_end_s=t_end)


def _quality(y_ws: np.ndarray, v_rail: np.ndarray, f_rail: np.ndarray) -> dict:
    """Leading wheelset lateral [m] and outer (right) wheel rail force [N] at the end;
    rms step-to-step change of v_rail_R [m/s]."""
    dv = np.diff(v_rail, axis=0) if len(v_rail) > 1 else np.zeros((1, 1))
    return {"y1_end_m": float(y_ws[-1, 0]) if y_ws.size else None,
            "F1_end_N": float(f_rail[-1, 0]) if f_rail.size else None,
            "v_rail_jitter_m_s": float(np.sqrt(np.mean(dv ** 2)))}


class _Track:
    """Per-step y_ws and v_rail_R from the master's transfer buffers."""

    def on_start(self, m):
        self.y, self.v, self.f = [], [], []
        self.vy = m.value("vehicle", "y_ws")
        self.wr = m.instances["wheelrail"]

    def on_step(self, m, t_ns, h_ns):
        self.y.append(self.vy.copy())
        self.v.append(np.asarray(self.wr.get("v_rail_R"), dtype=float))
        self.f.append(np.asarray(self.wr.get("F_rail_R"), dtype=float))


def _fixed_master(t_end: float, transfer: str = "ordered"):
    from railcosim.orchestrator.engine.master import Master
    from railcosim.orchestrator.engine.step_policies import (
        FixedPolicy,
        FixedPolicyParams,
        SwitchLocator,
        SwitchLocatorParams,
    )
    from railcosim.orchestrator.study.runner import build_system

    track = _Track()
    m = Master(build_system(_scenario(t_end)), policy=FixedPolicy(FixedPolicyParams(H)),
               locator=SwitchLocator(SwitchLocatorParams(locate=False)), observers=[track],
               transfer=transfer)
    error = ""
    with m:
        m.setup()
        try:
            m.run(t_end)
        except Exception as exc:  # a diverging run is a result here
            error = f"{type(exc).__name__}: {exc}"[:200]
        st = m.stats
    return {"wall_s": st.wall_time_s, "t_reached_s": st.t_reached_s, "steps": st.accepted,
            "rejected": st.rejected, "error": error,
            **_quality(np.array(track.y), np.array(track.v), np.array(track.f))}


def run_engine(engine: str, t_end: float, profile: bool = False) -> dict:
    """One engine, in this process; returns its figures."""
    if engine in ("a", "a0"):
        from railcosim.orchestrator.study.runner import run_scenario

        sc = _scenario(t_end)
        prof = None
        if profile:
            import cProfile

            prof = cProfile.Profile()
            prof.enable()
        res = run_scenario(sc)
        if prof is not None:
            prof.disable()
        st = res.stats
        cols = res.columns
        y = np.column_stack([cols[f"vehicle.y_ws[{i}]"] for i in range(1, 5)])
        v = np.column_stack([cols[f"wheelrail.v_rail_R[{i}]"] for i in range(1, 5)])
        f = np.column_stack([cols[f"wheelrail.F_rail_R[{i}]"] for i in range(1, 5)])
        out = {"wall_s": st.wall_time_s, "t_reached_s": st.t_reached_s, "steps": st.accepted,
               "rejected": st.rejected, "error": res.error or "", **_quality(y, v, f)}
        out["v_rail_jitter_m_s"] = None  # decimated record: not comparable
        if prof is not None:
            out["profile"] = _profile_groups(prof)
        return out
    if engine in ("b", "bj"):
        return _fixed_master(t_end, transfer="jacobi" if engine == "bj" else "ordered")
    if engine == "c":
        from railcosim.orchestrator.engines.reference_solver import ReferenceParams, run_reference
        from railcosim.orchestrator.study.runner import build_system

        ref = run_reference(build_system(_scenario(t_end)), t_end, ReferenceParams())
        cols = ref.columns
        def stack(name):
            return np.column_stack([cols[f"{name}[{i}]"] for i in range(1, 5)]) \
                if f"{name}[1]" in cols else np.zeros((0, 4))
        out = {"wall_s": ref.wall_time_s, "t_reached_s": float(cols["t_s"][-1]),
               "steps": ref.steps, "rejected": 0, "error": "",
               **_quality(stack("vehicle.y_ws"), stack("wheelrail.v_rail_R"),
                          stack("wheelrail.F_rail_R"))}
        out["v_rail_jitter_m_s"] = None  # RK4 stages: not a communication-step signal
        return out
    if engine == "d":
        from railcosim.orchestrator.engines.libcosim_cosim import (
            jacobi_master,
            libcosim_spec,
            run_libcosim,
        )
        from railcosim.orchestrator.study.runner import build_system

        m = jacobi_master(build_system(_scenario(t_end)), H)
        with m:
            m.setup()
            cols = [(r, row, i) for r, row in (("vehicle", "y_ws"), ("wheelrail", "v_rail_R"),
                                               ("wheelrail", "F_rail_R")) for i in range(4)]
            spec = libcosim_spec(m, t_end, cols)
        out = run_libcosim(spec)
        vals = out["values"]
        return {"wall_s": float(out["wall_time_s"]), "t_reached_s": out["steps"] * H,
                "steps": out["steps"], "rejected": 0, "error": out["error"],
                **_quality(vals[:, :4], vals[:, 4:8], vals[:, 8:])}
    raise SystemExit(f"unknown engine {engine!r}; allowed: {', '.join(ENGINES)}")


def _group(file: str) -> str | None:
    """Where code in ``file`` lives (None: numpy, builtins: charged to the caller)."""
    f = file.replace("\\", "/")
    if ("/common/slave_base" in f or "/common/slave_memory" in f or "/common/variables" in f
            or "pythonfmu" in f):
        return "FMU slave base / pythonfmu"
    if "/fmus/vehicle/" in f or "railcosim_vehicle" in f:
        return "Vehicle FMU (Python model)"
    if "/fmus/wheelrail/" in f or "railcosim_wheelrail" in f:
        return "WheelRail FMU (Python model)"
    if "/fmus/track/" in f or "railcosim_track" in f:
        return "Track FMU (Python model)"
    if "/orchestrator/" in f:
        return "railcosim master + recorder"
    if "/fmpy/" in f or "ctypes" in f:
        return "fmpy / ctypes FMI calls"
    if "numpy" in f or f == "~":
        return None
    return "other"


def _profile_groups(prof) -> dict:
    """Own time [s] grouped by FMU / layer; numpy and builtins are charged to their
    direct callers (their own time per caller, from the profile's caller table)."""
    import pstats

    groups: dict[str, float] = {}
    top: list[tuple[float, str]] = []
    st = pstats.Stats(prof)
    for (file, line, fn), (_cc, _nc, tt, _ct, callers) in st.stats.items():
        top.append((tt, f"{Path(file).name}:{line} {fn}"))
        g = _group(file)
        if g is not None:
            groups[g] = groups.get(g, 0.0) + tt
            continue
        charged = 0.0
        for (cfile, _cl, _cfn), stats in callers.items():
            cg = _group(cfile) or "numpy / builtins (called from numpy)"
            groups[cg] = groups.get(cg, 0.0) + stats[2]
            charged += stats[2]
        if tt > charged:
            groups["numpy / builtins (called from numpy)"] = groups.get(
                "numpy / builtins (called from numpy)", 0.0) + tt - charged
    top.sort(reverse=True)
    return {"groups": dict(sorted(groups.items(), key=lambda kv: -kv[1])),
            "top": [[round(t, 3), name] for t, name in top[:8]]}


#: run in a child: counts every FMI function fmpy calls (its ``_call``), runs
#: ``SCRIPT --child a --t-end T`` of any checkout, prints the counts
_COUNTING_CHILD = """
import collections, json, runpy, sys
import fmpy.fmi1 as f1
counts = collections.Counter()
call = f1._FMU._call
def counting_call(self, fname, *args):
    counts[fname] += 1
    return call(self, fname, *args)
f1._FMU._call = counting_call
script, t_end = sys.argv[1], sys.argv[2]
sys.argv = [script, "--child", "a", "--t-end", t_end]
try:
    runpy.run_path(script, run_name="__main__")
except SystemExit:
    pass
print("CALLS " + json.dumps(dict(counts)))
"""


def _run_child(python: str, root: Path, args: list[str], env: dict | None = None,
               code: str | None = None) -> tuple[dict | None, str]:
    """One child run in ``root`` with ``python``: (its RESULT, stdout+stderr tail)."""
    script = str(root / "benchmarks" / "bench_engines.py")
    cmd = [python, "-c", code, script, *args] if code else [python, script, *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=root,
                          env={**os.environ, **(env or {})})
    out: dict | None = None
    for ln in proc.stdout.splitlines():
        if ln.startswith("RESULT "):
            out = json.loads(ln[7:])
        elif ln.startswith("CALLS ") and out is not None:
            out["calls"] = json.loads(ln[6:])
    return out, (proc.stdout + proc.stderr)[-800:]


def compare_with_baseline(baseline: Path, t_end: float, repeat: int) -> None:
    """Engine (a) of this tree and of ``baseline``, alternately; medians and FMI calls."""
    trees = {"this tree": (sys.executable, ROOT),
             f"baseline {baseline}": (str(baseline / ".venv" / "bin" / "python"), baseline)}
    walls: dict[str, list[float]] = {name: [] for name in trees}
    for _ in range(repeat):
        for name, (python, root) in trees.items():
            r, tail = _run_child(python, root, ["--child", "a", "--t-end", str(t_end)])
            if r is None:
                raise SystemExit(f"{name}: engine a failed: {tail}")
            walls[name].append(r["wall_s"] / r["t_reached_s"])
    calls = {}
    for name, (python, root) in trees.items():
        r, tail = _run_child(python, root, [str(t_end)], code=_COUNTING_CHILD)
        if r is None or "calls" not in r:
            raise SystemExit(f"{name}: counting run failed: {tail}")
        calls[name] = (r["calls"], r["steps"])
    print(f"\nengine (a), t_end = {t_end:g} s, {repeat} alternating runs of each tree "
          "(wall time of the stepping per simulated second):")
    med = {name: float(np.median(w)) for name, w in walls.items()}
    for name, w in walls.items():
        print(f"  {name:40s} median {med[name]:.3f} s  (runs: "
              + ", ".join(f"{x:.3f}" for x in w) + ")")
    a, b = med.values()
    print(f"  ratio this tree / baseline: {a / b:.3f}")
    print("FMI calls per accepted step (whole run incl. setup / steps):")
    names = sorted({n for c, _ in calls.values() for n in c})
    print("  " + f"{'function':28s}" + "".join(f"{name[:24]:>26s}" for name in calls))
    for fn in names:
        print("  " + f"{fn:28s}" + "".join(f"{c.get(fn, 0) / st:26.2f}"
                                            for c, st in calls.values()))
    print("  " + f"{'all':28s}" + "".join(f"{sum(c.values()) / st:26.2f}"
                                          for c, st in calls.values()))


def _child(engine: str, t_end: float, profile: bool) -> None:
    t0 = time.perf_counter()
    out = run_engine(engine, t_end, profile)
    out["total_s"] = time.perf_counter() - t0
    out["maxrss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print("RESULT " + json.dumps(out))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-end", type=float, default=2.0, help="simulated time [s] (default 2)")
    ap.add_argument("--engines", default=",".join(ENGINES))
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--profile", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--no-profile", action="store_true", help="skip the profile of (a)")
    ap.add_argument("--baseline", type=Path, help="another checkout: engine (a) side by side")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each tree (--baseline)")
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child, args.t_end, args.profile)
        return 0
    if args.baseline:
        compare_with_baseline(args.baseline.resolve(), args.t_end, args.repeat)
        return 0
    results = {}
    for eng in args.engines.split(","):
        cmd = [sys.executable, __file__, "--child", eng, "--t-end", str(args.t_end)]
        env = {**os.environ, "RAILCOSIM_JIT": "0" if eng == "a0" else "1"}
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
        line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")), None)
        if line is None:
            print(f"{eng}: failed (exit {proc.returncode}): {proc.stderr[-500:]}")
            continue
        results[eng] = json.loads(line[7:])
    T = args.t_end
    print(f"\ndemo scenario {SCENARIO.name}, t_end = {T:g} s (entry spiral from t = 0), "
          "wall time of the stepping only; y1, F1: leading wheelset lateral and its outer "
          "wheel's rail force at t_end\n")
    print(f"{'engine':40s} {'wall/sim s':>10s} {'RTF':>6s} {'steps':>6s} {'rej':>4s} "
          f"{'peak RSS':>9s} {'y1 [mm]':>8s} {'F1 [kN]':>8s} {'v_rail jitter':>13s}")
    for eng, r in results.items():
        sim = r["t_reached_s"] or 1e-300
        jit = "" if r["v_rail_jitter_m_s"] is None else f"{r['v_rail_jitter_m_s']:.3g} m/s"
        y = "" if r["y1_end_m"] is None else f"{r['y1_end_m'] * 1e3:.4g}"
        f = "" if r["F1_end_N"] is None else f"{r['F1_end_N'] * 1e-3:.4g}"
        print(f"({eng}) {LABEL[eng]:35s} {r['wall_s'] / sim:10.2f} {sim / r['wall_s']:6.2f} "
              f"{r['steps']:6d} {r['rejected']:4d} {r['maxrss_MB']:7.0f}MB {y:>8s} {f:>8s} "
              f"{jit:>13s}" + (f"  ERROR: {r['error']}" if r["error"] else ""))

    def per(e):
        return results[e]["wall_s"] / results[e]["t_reached_s"]

    if "a" in results and "c" in results:
        print(f"\n(a)/(c) wall per simulated second: {per('a') / per('c'):.2f}")
    if "a" in results and "a0" in results:
        print(f"(a)/(a0) compiled kernels over numpy paths: {per('a') / per('a0'):.2f}")
    if "b" in results and "d" in results:
        print(f"(b)/(d) wall per simulated second: {per('b') / per('d'):.2f}")
    if "bj" in results and "d" in results:
        print(f"(bj)/(d) same algorithm, railcosim's master over libcosim: "
              f"{per('bj') / per('d'):.2f}")
    if "a" in results and not args.no_profile:
        cmd = [sys.executable, __file__, "--child", "a", "--t-end", str(T), "--profile"]
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")), None)
        if line:
            prof = json.loads(line[7:])["profile"]
            total = sum(prof["groups"].values())
            print(f"\nwhere the time of (a) goes (cProfile own time, {total:.1f} s profiled; "
                  "numpy and builtins charged to their callers):")
            for g, t in prof["groups"].items():
                print(f"  {g:38s} {t:6.2f} s  {100 * t / total:5.1f} %")
            print("  top functions: " + "; ".join(f"{n} {t:.2f} s" for t, n in prof["top"][:5]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
