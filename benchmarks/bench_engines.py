"""Wall time per simulated second, real-time factor and peak memory of every engine.

For the demo scenario (scenarios/paper/conventional_new_aar.toml, shortened to
``--t-end``), each engine runs in its own subprocess (so ``ru_maxrss`` is its own
peak memory):

a      co-simulation with rollback, paper policy (:func:`run_scenario`)
m      the floor: the same FMUs' model code in one process, no FMI layer and no
       slave bookkeeping, the same steps, policy, rejection and bisection
       (:mod:`monolithic_engine`); its figures must equal (a)'s
a0     as a with the FMUs on their numpy paths (``RAILCOSIM_JIT=0``: no compiled
       kernels, what a host without numba runs)
b      co-simulation at a fixed 0.5 ms, no rollback (switch locator ``locate=False``),
       ordered transfer
bj     railcosim's master on libcosim's algorithm (Jacobi transfer)
c      reference solver (:func:`run_reference`, default step 0.25 ms)
d      libcosim (libcosimpy, its own C++ master), the same three FMUs, fixed 0.5 ms

Wall time counts the stepping only (not loading the FMUs). Prints the ratios
(a)/(m), (b)/(m), (d)/(m) (over the floor), (a)/(c), (b)/(d) and (a)/(a0); whether
(m)'s leading-outer-wheel figures equal (a)'s; the FMI calls per accepted step
(counted in a separate run at fmpy's ``_call`` and at the FMI functions the
master calls directly); and for (a) where the time goes (own time grouped by
layer, then per accepted step as physics, FMU layer, FMI calls and master, by
cProfile and by sampling, bench_split.py, beside the floor (m) per step). The
quality columns compare the fixed-step and Jacobi runs (b, bj, d) with the
rollback run: the leading wheelset's position and outer-wheel rail force at
``t_end``, and the rms step-to-step change of the rail velocity (jitter; a
rail-velocity loop across an FMU boundary, as in the first cut, made it
alternate from step to step).

``--baseline DIR`` (another checkout with its own ``.venv`` and built FMUs, e.g.
``git worktree add DIR <commit>`` and ``make build`` there): with ``--engines a``
(or ``a,m``) runs engine (a) of both trees and the floor (m) on each tree's FMUs
(this tree's engine, the other tree's model code) alternately, ``--repeat``
times each, and prints the medians, (a) this / baseline, (a)/(m) of each tree,
the FMI calls per accepted step of both and the per-step split of both; with
more engines, first this tree's table, then the baseline's own script's table
for the same engines, then the same comparison.

    .venv/bin/python benchmarks/bench_engines.py [--t-end 2] [--engines a,b,bj,c,d]
    .venv/bin/python benchmarks/bench_engines.py --engines a --baseline ../base --repeat 3
    .venv/bin/python benchmarks/bench_engines.py --t-end 2 --baseline ../base  # everything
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

sys.path.insert(0, str(Path(__file__).resolve().parent))  # run by path or through runpy
from bench_split import (  # noqa: E402
    COUNTING_CHILD,
    SamplingProfile,
    SteppingProfile,
    print_calls,
    print_split,
    profile_groups,
)

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios/paper/conventional_new_aar.toml"
ENGINES = ("a", "m", "a0", "b", "bj", "c", "d")
LABEL = {"a": "cosim, rollback, paper policy", "m": "monolithic, no FMI (the floor)",
         "a0": "  same, numpy paths (RAILCOSIM_JIT=0)",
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
    from railcosim.orchestrator.cosim.master import Master
    from railcosim.orchestrator.cosim.step_policies import (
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


#: the demo's figures of the leading outer wheel (summary.json ``leading_outer_wheel``)
FIGURES = ("lateral_force_steady_N", "lateral_force_peak_N", "lateral_force_peak_time_s",
           "work_steady_J_per_m", "work_peak_J_per_m")


def _scenario_result(res) -> dict:
    """The figures of a run_scenario-like Result (engines a, a0, m)."""
    st = res.stats
    cols = res.columns
    y = np.column_stack([cols[f"vehicle.y_ws[{i}]"] for i in range(1, 5)])
    v = np.column_stack([cols[f"wheelrail.v_rail_R[{i}]"] for i in range(1, 5)])
    f = np.column_stack([cols[f"wheelrail.F_rail_R[{i}]"] for i in range(1, 5)])
    out = {"wall_s": st.wall_time_s, "t_reached_s": st.t_reached_s, "steps": st.accepted,
           "rejected": st.rejected, "error": res.error or "", **_quality(y, v, f)}
    out["v_rail_jitter_m_s"] = None  # decimated record: not comparable
    lead = res.summary["leading_outer_wheel"]
    out["figures"] = {k: lead[k] for k in FIGURES}
    return out


def run_engine(engine: str, t_end: float, profile: str = "",
               fmu_dir: Path | None = None) -> dict:
    """One engine, in this process; returns its figures (``fmu_dir``: engine m only,
    the FMUs whose model code it runs; default this tree's; ``profile``: engine a
    only, ``"cprofile"`` or ``"sample"``, bench_split.py)."""
    if engine in ("a", "a0"):
        from railcosim.orchestrator.study.runner import run_scenario

        sc = _scenario(t_end)
        window = {"cprofile": SteppingProfile, "sample": SamplingProfile}.get(profile)
        observer = window() if window else None
        res = run_scenario(sc, observers=[observer] if observer else [])
        out = _scenario_result(res)
        if isinstance(observer, SteppingProfile):
            out["profile"] = profile_groups(observer.prof)
        elif isinstance(observer, SamplingProfile):
            out["sampled"] = observer.result()
        return out
    if engine == "m":
        from monolithic_engine import run_monolithic_scenario

        from railcosim.orchestrator.study.runner import build_system

        sc = _scenario(t_end)
        return _scenario_result(run_monolithic_scenario(sc, build_system(sc, fmu_dir)))
    if engine in ("b", "bj"):
        return _fixed_master(t_end, transfer="jacobi" if engine == "bj" else "ordered")
    if engine == "c":
        from railcosim.analysis.reference_solver import ReferenceParams, run_reference
        from railcosim.orchestrator.engines.reference_system import model_inputs
        from railcosim.orchestrator.study.runner import build_system

        ref = run_reference(model_inputs(build_system(_scenario(t_end))), t_end,
                            ReferenceParams())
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


def _run_child(python: str, root: Path, args: list[str], env: dict | None = None,
               code: str | None = None) -> tuple[dict | None, str]:
    """One child run of this script with ``python`` (a tree's environment, so the
    tree's own railcosim) in ``root`` (so its ``build/fmus``): (its RESULT,
    stdout+stderr tail)."""
    script = str(Path(__file__).resolve())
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


def _figures_match(fa: dict | None, fm: dict | None) -> str:
    """How (m)'s figures compare with (a)'s: identical, or the largest relative difference."""
    if not fa or not fm:
        return "figures not available"
    rel = max((abs(fa[k] - fm[k]) / max(abs(fa[k]), abs(fm[k]), 1e-300)
               for k in fa if fa[k] is not None and fm.get(k) is not None), default=0.0)
    return "bit-identical" if fa == fm else f"largest relative difference {rel:.3g}"


def _count_calls(python: str, root: Path, t_end: float) -> tuple[dict, int]:
    r, tail = _run_child(python, root, [str(t_end)], code=COUNTING_CHILD)
    if r is None or "calls" not in r:
        raise SystemExit(f"{root}: counting run failed: {tail}")
    return r["calls"], r["steps"]


def _profile(python: str, root: Path, t_end: float) -> tuple[dict | None, dict | None]:
    """The cProfile and the sampled split of (a), each from its own run."""
    found = []
    for how in ("cprofile", "sample"):
        r, _tail = _run_child(python, root, ["--child", "a", "--t-end", str(t_end),
                                             "--profile", how])
        found.append(None if r is None else r.get("profile" if how == "cprofile"
                                                  else "sampled"))
    return found[0], found[1]


def compare_with_baseline(baseline: Path, t_end: float, repeat: int) -> None:
    """Engine (a) of this tree and of ``baseline`` and the floor (m) on each tree's
    FMUs, alternately; medians, (a)/(m), FMI calls and the per-step split of both."""
    trees = {"this tree": (sys.executable, ROOT),
             f"baseline {baseline}": (str(baseline / ".venv" / "bin" / "python"), baseline)}
    walls: dict[tuple[str, str], list[float]] = {(n, e): [] for n in trees for e in "am"}
    last: dict[tuple[str, str], dict] = {}
    for _ in range(repeat):
        for name, (python, root) in trees.items():
            runs = {"a": (python, root, ["--child", "a", "--t-end", str(t_end)]),
                    "m": (sys.executable, ROOT, ["--child", "m", "--t-end", str(t_end),
                                                 "--fmu-dir", str(root / "build" / "fmus")])}
            for eng, (py, rt, args) in runs.items():
                r, tail = _run_child(py, rt, args)
                if r is None:
                    raise SystemExit(f"{name}: engine {eng} failed: {tail}")
                walls[(name, eng)].append(r["wall_s"] / r["t_reached_s"])
                last[(name, eng)] = r
    print(f"\nengine (a) and the floor (m) on each tree's FMUs, t_end = {t_end:g} s, {repeat} "
          "alternating runs of each (wall time of the stepping per simulated second):")
    med = {k: float(np.median(w)) for k, w in walls.items()}
    for (name, eng), w in walls.items():
        print(f"  ({eng}) {name:40s} median {med[(name, eng)]:.3f} s  (runs: "
              + ", ".join(f"{x:.3f}" for x in w) + ")")
    (this, base) = trees
    print(f"  (a) this tree / baseline: {med[(this, 'a')] / med[(base, 'a')]:.3f}")
    for name in trees:
        ra, rm = last[(name, "a")], last[(name, "m")]
        print(f"  {name}: (a)/(m) {med[(name, 'a')] / med[(name, 'm')]:.2f}; (m)'s figures "
              f"against (a)'s: {_figures_match(ra.get('figures'), rm.get('figures'))}; "
              f"steps (a) {ra['steps']} (m) {rm['steps']}; peak RSS (a) {ra['maxrss_MB']:.0f} MB")
    print_calls({name: _count_calls(py, rt, t_end) for name, (py, rt) in trees.items()})
    for name, (python, root) in trees.items():
        prof, sampled = _profile(python, root, t_end)
        if prof is not None:
            r = last[(name, "a")]
            print_split(name, prof, r["steps"], med[(name, "a")] * r["t_reached_s"],
                        med[(name, "m")] * last[(name, "m")]["t_reached_s"]
                        / last[(name, "m")]["steps"], sampled)


def _child(engine: str, t_end: float, profile: str, fmu_dir: Path | None) -> None:
    t0 = time.perf_counter()
    out = run_engine(engine, t_end, profile, fmu_dir)
    out["total_s"] = time.perf_counter() - t0
    out["maxrss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print("RESULT " + json.dumps(out))


def _table(results: dict, T: float) -> None:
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


def _ratios(results: dict) -> None:
    def per(e):
        return results[e]["wall_s"] / results[e]["t_reached_s"]

    print()
    for num, den, what in (("a", "m", "co-simulation over the floor (target <= 2.0)"),
                           ("b", "m", "fixed step, no rollback, over the floor"),
                           ("d", "m", "libcosim over the floor (target <= 3.0)"),
                           ("a", "c", ""), ("a", "a0", "compiled kernels over numpy paths"),
                           ("b", "d", ""), ("bj", "d", "same algorithm, railcosim's master "
                                                       "over libcosim")):
        if num in results and den in results:
            print(f"({num})/({den}) wall per simulated second: {per(num) / per(den):.2f}"
                  + (f"  ({what})" if what else ""))
    if "a" in results and "m" in results:
        fa, fm = results["a"].get("figures"), results["m"].get("figures")
        print(f"(m)'s leading-outer-wheel figures against (a)'s: {_figures_match(fa, fm)}")
        for k in FIGURES:
            print(f"  {k:28s} (a) {fa[k]!r:>24s}  (m) {fm[k]!r:>24s}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-end", type=float, default=2.0, help="simulated time [s] (default 2)")
    ap.add_argument("--engines", default=",".join(ENGINES))
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--profile", choices=("cprofile", "sample"), default="",
                    help=argparse.SUPPRESS)
    ap.add_argument("--fmu-dir", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--no-profile", action="store_true", help="skip the profile of (a)")
    ap.add_argument("--baseline", type=Path, help="another checkout: (a) and (m) side by side")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each tree (--baseline)")
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child, args.t_end, args.profile, args.fmu_dir)
        return 0
    engines = [e for e in args.engines.split(",") if e]
    if args.baseline and set(engines) <= {"a", "m"}:
        compare_with_baseline(args.baseline.resolve(), args.t_end, args.repeat)
        return 0
    results = {}
    for eng in engines:
        cmd = [sys.executable, __file__, "--child", eng, "--t-end", str(args.t_end)]
        env = {**os.environ, "RAILCOSIM_JIT": "0" if eng == "a0" else "1"}
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env)
        line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")), None)
        if line is None:
            print(f"{eng}: failed (exit {proc.returncode}): {proc.stderr[-500:]}")
            continue
        results[eng] = json.loads(line[7:])
    _table(results, args.t_end)
    _ratios(results)
    if "a" in results:
        print()
        print_calls({"this tree": _count_calls(sys.executable, ROOT, args.t_end)})
    if "a" in results and not args.no_profile:
        prof, sampled = _profile(sys.executable, ROOT, args.t_end)
        if prof is not None:
            floor = (results["m"]["wall_s"] / results["m"]["steps"]) if "m" in results else None
            print_split("this tree", prof, results["a"]["steps"], results["a"]["wall_s"], floor,
                        sampled)
    if args.baseline:
        base = args.baseline.resolve()
        old = [e for e in engines if e != "m"]
        print(f"\n--- the baseline's own bench_engines.py ({base}), engines {','.join(old)}:")
        proc = subprocess.run([str(base / ".venv" / "bin" / "python"),
                               str(base / "benchmarks" / "bench_engines.py"), "--engines",
                               ",".join(old), "--t-end", str(args.t_end), "--no-profile"],
                              capture_output=True, text=True, cwd=base)
        print(proc.stdout[-6000:] + proc.stderr[-500:])
        compare_with_baseline(base, args.t_end, args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
