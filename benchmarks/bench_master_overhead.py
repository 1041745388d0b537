"""Wall time per communication step of the master, and where it goes.

Runs the fake Vehicle/WheelRail FMUs of the tests with the real Track.fmu (or,
with ``--real``, the three FMUs of ``--fmu-dir``, default build/fmus/, set up for
the demo scenario and started at ``--t0`` in the curve) and times, per communication
step: the whole step (paper policy, no mode change), the transfer alone
(9 FMI get/set calls for the default wiring), the state snapshot + free of all
FMUs, the doStep calls, and the master's own Python time in its per-step path
(the step minus the time inside FMU calls, by cProfile).

    .venv/bin/python benchmarks/bench_master_overhead.py [--real [--fmu-dir D]] [--steps N]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "fakes"))


def fake_fmus(tmp: Path) -> dict[str, Path]:
    from fake_fmus import build_fakes, track_fmu

    fakes = build_fakes(tmp)
    return {"track": track_fmu(tmp), "wheelrail": fakes["FakeWheelRail"],
            "vehicle": fakes["FakeVehicle"]}


def per_call(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--real", action="store_true", help="the real FMUs, demo scenario")
    ap.add_argument("--fmu-dir", type=Path, default=REPO / "build" / "fmus")
    ap.add_argument("--t0", type=float, default=0.5, help="--real: run to t0 first [s]")
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()

    from railcosim.orchestrator.cosim.master import Master
    from railcosim.orchestrator.cosim.system import default_system

    with tempfile.TemporaryDirectory() as tmp:
        if args.real:
            from railcosim.orchestrator.study.runner import build_system
            from railcosim.orchestrator.study.scenario import load_scenario

            sc = load_scenario(REPO / "scenarios" / "paper" / "conventional_new_aar.toml")
            m = Master(build_system(sc, args.fmu_dir))
            m.setup()
            m.run(args.t0)
        else:
            params = {"track": {"curve_degrees": 10.0, "tangent_length": 50.0},
                      "vehicle": {"y_rate": -1e-4}}  # off the flange: no mode change
            m = Master(default_system(paths=fake_fmus(Path(tmp)), parameters=params))
            m.setup()
        n = args.steps
        h = 750_000
        t0 = time.perf_counter()
        for _ in range(n):
            m.step(h)
        full = (time.perf_counter() - t0) / n
        transfer = per_call(m.transfer, n)

        ex = m.execution

        def snap() -> None:
            s = ex.save(1, m.t_ns)
            ex.free(s)

        snapshot = per_call(snap, n)
        state = {"t": m.t_ns}

        def dostep() -> None:
            for inst in ex.instances.values():
                inst.do_step(state["t"] * 1e-9, h * 1e-9)
            state["t"] += h

        dostep_t = per_call(dostep, n)
        m.transfer()
        m.t_ns = state["t"]
        # master's own Python time in the per-step path (excluding FMU calls)
        prof = cProfile.Profile()
        prof.enable()
        for _ in range(n):
            m.step(h)
        prof.disable()
        st = pstats.Stats(prof)
        own = 0.0
        for (file, _line, _fn), (_cc, _nc, tt, _ct, _callers) in st.stats.items():
            if "/orchestrator/" in file:
                own += tt
        prof_total = sum(v[2] for v in st.stats.values())
        m.close()
    what = (f"{args.fmu_dir} (real, demo scenario from t = {args.t0} s)" if args.real
            else "fake Vehicle/WheelRail + Track.fmu")
    print(f"FMUs: {what}")
    print(f"steps timed: {n}, h = 0.75 ms")
    print(f"  whole communication step      {full * 1e6:8.1f} us  (RTF {0.75e-3 / full:.2f})")
    print(f"  transfer (gets/sets, modes)   {transfer * 1e6:8.1f} us")
    print(f"  snapshot + free, all FMUs     {snapshot * 1e6:8.1f} us")
    print(f"  doStep, all FMUs              {dostep_t * 1e6:8.1f} us")
    print(f"  master's own Python per step  {own / n * 1e6:8.1f} us "
          f"({100 * own / prof_total:.1f}% of profiled time; profiler inflates all figures)")


if __name__ == "__main__":
    main()
