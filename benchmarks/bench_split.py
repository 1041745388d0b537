"""Where the time of engine (a) goes, and how many FMI calls it makes (bench_engines.py).

:func:`profile_groups` charges cProfile's own time to the layer whose file it is in
(numpy and builtins to their direct callers); :data:`CATEGORY` folds the layers
into the issue's four parts of a communication step: physics (the FMUs' model
code and the compiled kernels it calls), the FMU layer (slave base, pythonfmu),
the FMI calls (fmpy, ctypes and the C runtime's own time, which cProfile sees as
the ctypes call) and the master (railcosim's master and recorder).
:data:`COUNTING_CHILD` counts every FMI function fmpy calls (at its ``_call``).
"""

from __future__ import annotations

from pathlib import Path

#: layer -> part of a communication step
CATEGORY = {
    "Vehicle FMU (Python model)": "physics",
    "WheelRail FMU (Python model)": "physics",
    "Track FMU (Python model)": "physics",
    "FMU slave base / pythonfmu": "FMU layer (slave base)",
    "fmpy / ctypes FMI calls": "FMI calls (fmpy, ctypes, C runtime)",
    "railcosim master + recorder": "master + recorder",
    "numpy / builtins (called from numpy)": "other",
    "other": "other",
}
PARTS = ("physics", "FMU layer (slave base)", "FMI calls (fmpy, ctypes, C runtime)",
         "master + recorder", "other")
NUMPY = "numpy / builtins (called from numpy)"


class SteppingProfile:
    """An observer that profiles the stepping only (``on_start`` to ``on_end``), not the
    loading of the FMUs, the kernels or the scenario."""

    def __init__(self) -> None:
        import cProfile

        self.prof = cProfile.Profile()

    def on_start(self, master) -> None:
        self.prof.enable()

    def on_end(self, master, error) -> None:
        self.prof.disable()


def group(file: str) -> str | None:
    """Where code in ``file`` lives (None: numpy, builtins: charged to the caller)."""
    f = file.replace("\\", "/")
    if ("/common/slave_base" in f or "/common/slave_memory" in f
            or "/common/slave_snapshot" in f or "/common/variables" in f or "pythonfmu" in f):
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


def profile_groups(prof) -> dict:
    """Own time [s] grouped by layer; numpy and builtins are charged to their direct
    callers (their own time per caller, from the profile's caller table)."""
    import pstats

    groups: dict[str, float] = {}
    top: list[tuple[float, str]] = []
    st = pstats.Stats(prof)
    for (file, line, fn), (_cc, _nc, tt, _ct, callers) in st.stats.items():
        top.append((tt, f"{Path(file).name}:{line} {fn}"))
        g = group(file)
        if g is not None:
            groups[g] = groups.get(g, 0.0) + tt
            continue
        charged = 0.0
        for (cfile, _cl, _cfn), stats in callers.items():
            cg = group(cfile) or NUMPY
            groups[cg] = groups.get(cg, 0.0) + stats[2]
            charged += stats[2]
        if tt > charged:
            groups[NUMPY] = groups.get(NUMPY, 0.0) + tt - charged
    top.sort(reverse=True)
    return {"groups": dict(sorted(groups.items(), key=lambda kv: -kv[1])),
            "top": [[round(t, 3), name] for t, name in top[:8]]}


def parts(groups: dict[str, float]) -> dict[str, float]:
    """The layers folded into :data:`PARTS` (an unknown layer counts as other)."""
    out = dict.fromkeys(PARTS, 0.0)
    for g, t in groups.items():
        out[CATEGORY.get(g, "other")] += t
    return out


def print_split(name: str, prof: dict, steps: int, wall_s: float,
                floor_s: float | None = None) -> None:
    """The per-step split of one profiled run of (a): each part's share of the profiled
    own time, and that share of the unprofiled wall time ``wall_s`` per accepted step
    (cProfile inflates Python-heavy parts, so the shares are indicative);
    ``floor_s``: the monolithic engine's wall time per step, measured."""
    total = sum(prof["groups"].values())
    print(f"\nwhere the time of (a) goes, {name} (cProfile own time of the stepping, "
          f"{total:.1f} s profiled; numpy and builtins charged to their callers):")
    for g, t in prof["groups"].items():
        print(f"  {g:38s} {t:6.2f} s  {100 * t / total:5.1f} %")
    print("  top functions: " + "; ".join(f"{n} {t:.2f} s" for t, n in prof["top"][:5]))
    print(f"per accepted step ({steps} steps; the share of the unprofiled wall time "
          f"{wall_s:.2f} s):")
    for part, t in parts(prof["groups"]).items():
        print(f"  {part:38s} {1e6 * wall_s * t / total / steps:8.1f} us  "
              f"{100 * t / total:5.1f} %")
    print(f"  {'all':38s} {1e6 * wall_s / steps:8.1f} us")
    fmi = sum(t for p, t in parts(prof["groups"]).items() if p.startswith(("FMU", "FMI")))
    print(f"  FMI layer (FMU layer + FMI calls): {100 * fmi / total:.1f} % of (a)")
    if floor_s is not None:
        print(f"  the floor, measured: (m) {1e6 * floor_s:.1f} us per accepted step")


#: run in a child: counts every FMI function fmpy calls (its ``_call``), runs
#: ``SCRIPT --child a --t-end T`` of any checkout, prints the counts
COUNTING_CHILD = """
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


def print_calls(calls: dict[str, tuple[dict[str, int], int]]) -> None:
    """FMI calls per accepted step, per function, of each named run."""
    print("FMI calls per accepted step (whole run incl. setup / accepted steps):")
    names = sorted({n for c, _ in calls.values() for n in c})
    print("  " + f"{'function':28s}" + "".join(f"{name[:24]:>26s}" for name in calls))
    for fn in names:
        print("  " + f"{fn:28s}" + "".join(f"{c.get(fn, 0) / st:26.2f}"
                                            for c, st in calls.values()))
    print("  " + f"{'all':28s}" + "".join(f"{sum(c.values()) / st:26.2f}"
                                          for c, st in calls.values()))
