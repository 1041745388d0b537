"""Where the time of engine (a) goes, and how many FMI calls it makes (bench_engines.py).

Two measures of the same split, each from its own run of (a):

- cProfile (:class:`SteppingProfile`, :func:`profile_groups`): own time charged to
  the layer whose file it is in (numpy and builtins to their direct callers).
  Deterministic, but it adds a fixed cost to every Python call, so the layers made
  of many small calls (slave base, FMI wrappers, master) look larger than they are;
- sampling (:class:`SamplingProfile`): a wall-clock timer (``ITIMER_REAL``; the
  CPU-time one ticks at only 100 Hz here) interrupts the run every
  :data:`SAMPLE_INTERVAL_S`; each sample is charged to the layer of the innermost
  Python frame that is not numpy's (time in C, a kernel or a ctypes call, is seen
  at the next bytecode of its caller, and so is time the process waited for a
  core, which spreads it in proportion). It adds nothing per call (a few per cent
  in all, spread evenly), so its shares are not biased towards small calls; its
  error is statistical (printed).

:data:`CATEGORY` folds the layers into the issue's parts of a communication step:
physics (the FMUs' model code and the compiled kernels it calls), the FMU layer
(slave base, pythonfmu), the FMI calls (the master's FMI wrappers in
``fmu_instance.py``, fmpy, ctypes and the C runtime's own time, which both
measures see in the caller of the ctypes call) and the master (railcosim's
master and recorder). :data:`COUNTING_CHILD` counts every FMI call (at fmpy's
``_call`` and at the functions the master binds, ``fmu_instance.fmi_function``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: layer -> part of a communication step
CATEGORY = {
    "Vehicle FMU (Python model)": "physics",
    "WheelRail FMU (Python model)": "physics",
    "Track FMU (Python model)": "physics",
    "FMU slave base / pythonfmu": "FMU layer (slave base)",
    "FMI calls: fmu_instance, fmpy, ctypes": "FMI calls (fmpy, ctypes, C runtime)",
    "railcosim master + recorder": "master + recorder",
    "numpy / builtins (called from numpy)": "other",
    "other": "other",
}
PARTS = ("physics", "FMU layer (slave base)", "FMI calls (fmpy, ctypes, C runtime)",
         "master + recorder", "other")
NUMPY = "numpy / builtins (called from numpy)"
FMI_CALLS = "FMI calls: fmu_instance, fmpy, ctypes"
#: CPU time between two samples of :class:`SamplingProfile` [s]
SAMPLE_INTERVAL_S = 5e-4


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


class SamplingProfile:
    """An observer that samples the stepping (``on_start`` to ``on_end``) on a
    wall-clock timer: :attr:`groups` counts the samples per layer (:func:`sample_group`)."""

    def __init__(self, interval_s: float = SAMPLE_INTERVAL_S) -> None:
        self.interval_s = interval_s
        self.groups: dict[str, int] = {}
        self._previous: Any = None

    def _sample(self, signum: int, frame: Any) -> None:
        g = sample_group(frame)
        self.groups[g] = self.groups.get(g, 0) + 1

    def on_start(self, master: Any) -> None:
        import signal

        self._previous = signal.signal(signal.SIGALRM, self._sample)
        signal.setitimer(signal.ITIMER_REAL, self.interval_s, self.interval_s)

    def on_end(self, master: Any, error: Any) -> None:
        import signal

        signal.setitimer(signal.ITIMER_REAL, 0.0, 0.0)
        signal.signal(signal.SIGALRM, self._previous or signal.SIG_DFL)

    def result(self) -> dict:
        """The sample counts per layer, largest first."""
        return {"groups": dict(sorted(self.groups.items(), key=lambda kv: -kv[1])),
                "samples": sum(self.groups.values()), "interval_s": self.interval_s}


def sample_group(frame: Any) -> str:
    """The layer of a sample: that of the innermost frame not in numpy (or this file)."""
    while frame is not None:
        f = frame.f_code.co_filename
        if not f.endswith("bench_split.py"):
            g = group(f)
            if g is not None:
                return g
        frame = frame.f_back
    return NUMPY


def group(file: str) -> str | None:
    """Where code in ``file`` lives (None: numpy, numba, builtins: charged to the caller)."""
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
    if f.endswith("/fmu_instance.py") or "/fmpy/" in f or "ctypes" in f:
        return FMI_CALLS  # the master's FMI wrappers, fmpy's, ctypes
    if "/orchestrator/" in f:
        return "railcosim master + recorder"
    if "numpy" in f or "/numba/" in f or f == "~":
        return None  # numpy, numba's runtime helpers (called by a kernel), builtins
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


def _fmi_share(shares: dict[str, float]) -> float:
    return sum(t for p, t in shares.items() if p.startswith(("FMU", "FMI")))


def print_split(name: str, prof: dict, steps: int, wall_s: float,
                floor_s: float | None = None, sampled: dict | None = None) -> None:
    """The per-step split of (a): each part's share by cProfile (``prof``, own time)
    and by sampling (``sampled``, :class:`SamplingProfile`), and that share of the
    unprofiled wall time ``wall_s`` per accepted step; ``floor_s``: the monolithic
    engine's wall time per step, measured."""
    total = sum(prof["groups"].values())
    print(f"\nwhere the time of (a) goes, {name} (cProfile own time of the stepping, "
          f"{total:.1f} s profiled; numpy and builtins charged to their callers):")
    for g, t in prof["groups"].items():
        print(f"  {g:38s} {t:6.2f} s  {100 * t / total:5.1f} %")
    print("  top functions: " + "; ".join(f"{n} {t:.2f} s" for t, n in prof["top"][:5]))
    by_prof = {p: t / total for p, t in parts(prof["groups"]).items()}
    by_samp: dict[str, float] = {}
    n = 0
    if sampled and sampled.get("samples"):
        n = sampled["samples"]
        by_samp = {p: c / n for p, c in parts(sampled["groups"]).items()}
        print(f"sampled ({n} samples every {1e3 * sampled['interval_s']:.2f} ms of wall "
              "time, innermost non-numpy Python frame): "
              + "; ".join(f"{g} {100 * c / n:.1f} %" for g, c in sampled["groups"].items()))
    print(f"per accepted step ({steps} steps; each share of the unprofiled wall time "
          f"{wall_s:.2f} s), cProfile" + (" | sampling" if by_samp else "") + ":")
    for part, share in by_prof.items():
        line = f"  {part:38s} {1e6 * wall_s * share / steps:8.1f} us  {100 * share:5.1f} %"
        if by_samp:
            sh = by_samp[part]
            line += f"  | {1e6 * wall_s * sh / steps:8.1f} us  {100 * sh:5.1f} %"
        print(line)
    print(f"  {'all':38s} {1e6 * wall_s / steps:8.1f} us")
    line = f"  FMI layer (FMU layer + FMI calls): cProfile {100 * _fmi_share(by_prof):.1f} %"
    if by_samp:
        share = _fmi_share(by_samp)
        err = 100 * (share * (1 - share) / n) ** 0.5
        line += f", sampling {100 * share:.1f} % (+- {err:.1f}, 1 sigma)"
    print(line + " of (a)")
    if floor_s is not None:
        print(f"  the floor, measured: (m) {1e6 * floor_s:.1f} us per accepted step; "
              f"(a) - (m) {100 * (1 - floor_s * steps / wall_s):.1f} % of (a)")


#: run in a child: counts every FMI function fmpy calls (its ``_call``) and those
#: the master calls directly (``fmu_instance.CALL_COUNTS``), runs
#: ``SCRIPT --child a --t-end T`` of any checkout, prints the counts
COUNTING_CHILD = """
import collections, importlib, json, runpy, sys
import fmpy.fmi1 as f1
counts = collections.Counter()
call = f1._FMU._call
def counting_call(self, fname, *args):
    counts[fname] += 1
    return call(self, fname, *args)
f1._FMU._call = counting_call
for mod in ("railcosim.orchestrator.cosim.fmu_instance",):
    try:
        m = importlib.import_module(mod)
    except ImportError:
        continue
    if hasattr(m, "CALL_COUNTS"):  # the calls the master makes without fmpy's _call
        m.CALL_COUNTS = counts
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
