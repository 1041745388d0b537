"""The demo (or its first seconds) under railcosim's master, libcosim and the container FMU.

    .venv/bin/python benchmarks/compare_generic_masters.py [--t-end 10.75] [--layout curve]

Runs the scenario three ways and prints the leading outer wheel's steady and
peak lateral force and contact work side by side, each summary computed by the
same code (results.summarize):

1. railcosim's master (``railcosim run``, the default engine);
2. libcosim's own master (``railcosim run --engine libcosim``);
3. the whole system as one FMU (``railcosim export-fmu``) under ``fmpy simulate``
   (a fresh interpreter), recording the outputs the summary reads at every 0.5 ms
   step (``--output-interval``: fmpy's default doubles the DefaultExperiment's step
   until at most 1000 samples remain, 16 ms for the demo, and fmpy also steps the
   container by that interval).

Wall times are of each run alone (numba compilation included for 2 and 3: both
hosts unpack the FMUs into fresh folders).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios/paper/conventional_new_aar.toml"
#: the rows results.summarize reads (lateral force, work, modes, wheelset motion)
SUMMARY_ROWS = (("wheelrail", "Y_L"), ("wheelrail", "Y_R"), ("wheelrail", "W_L"),
                ("wheelrail", "W_R"), ("wheelrail", "mode"), ("vehicle", "y_ws"),
                ("vehicle", "psi_ws"))


def run_container(sc, workdir: Path):
    """Export, ``fmpy simulate`` in a fresh interpreter, and summarise the record."""
    import csv

    from railcosim.orchestrator.engines.base import PEAK_ROWS
    from railcosim.orchestrator.engines.libcosim_cosim import as_result
    from railcosim.orchestrator.exchange.container_export import STEP_S, export_container
    from railcosim.orchestrator.study.runner import build_system

    fmu = export_container(sc, workdir / "system.fmu")
    columns = [(role, row, i) for role, row in SUMMARY_ROWS for i in range(4)]
    names = [f"{role}.{row}[{i + 1}]" for role, row, i in columns]
    out_csv = workdir / "container.csv"
    cmd = [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())",
           "simulate", str(fmu), "--stop-time", repr(sc.t_end_s), "--output-interval",
           repr(STEP_S), "--output-file", str(out_csv), "--output-variables", *names]
    wall0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - wall0
    if proc.returncode != 0:
        raise SystemExit(f"fmpy simulate failed: {proc.stderr[-2000:]}")
    with out_csv.open() as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    t = data[:, head.index("time")]
    values = np.column_stack([data[:, head.index(n)] for n in names])
    out = {"t": t, "values": values, "steps": int(round(t[-1] / STEP_S)),
           "wall_time_s": wall, "error": "", "step_s": STEP_S}
    return as_result(sc, build_system(sc), out, columns, peak_rows=PEAK_ROWS), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-end", default=None, help="end time [s] (default: the scenario's)")
    ap.add_argument("--layout", default=None, choices=("curve", "tangent"))
    args = ap.parse_args()

    from railcosim.orchestrator.study.runner import run_scenario
    from railcosim.orchestrator.study.scenario import load_scenario

    overrides = {}
    if args.t_end is not None:
        overrides["run.t_end"] = f'"{float(args.t_end)} s"'
    if args.layout is not None:
        overrides["track.layout"] = f'"{args.layout}"'
    sc = load_scenario(SCENARIO, overrides)
    results = {}
    wall0 = time.perf_counter()
    results["railcosim master"] = (run_scenario(sc), time.perf_counter() - wall0)
    wall0 = time.perf_counter()
    results["libcosim (0.5 ms)"] = (run_scenario(sc, engine="libcosim"),
                                    time.perf_counter() - wall0)
    with tempfile.TemporaryDirectory() as tmp:
        results["container FMU (0.5 ms)"] = run_container(sc, Path(tmp))
    keys = (("lateral_force_steady_N", "N"), ("lateral_force_peak_N", "N"),
            ("lateral_force_peak_time_s", "s"), ("work_steady_J_per_m", "J/m"),
            ("work_peak_J_per_m", "J/m"))
    ref = results["railcosim master"][0].summary["leading_outer_wheel"]
    print(f"{sc.name}, t_end = {sc.t_end_s:g} s, layout {sc.track.layout}: "
          "leading outer wheel")
    print(f"{'engine':24s}" + "".join(f"{k:>28s}" for k, _u in keys) + f"{'wall [s]':>10s}")
    for name, (res, wall) in results.items():
        lo = res.summary["leading_outer_wheel"]
        cells = []
        for k, unit in keys:
            v, r = lo[k], ref[k]
            if v is None:
                cells.append(f"{'n/a':>28s}")
            elif r and unit != "s" and name != "railcosim master":
                cells.append(f"{v:>14.5g} {unit:3s} ({100 * (v / r - 1):+7.2f} %)")
            else:
                cells.append(f"{v:>14.5g} {unit:3s}{'':12s}")
        first = [ws["first_two_point_time_s"] for ws in res.summary["wheelsets"]]
        print(f"{name:24s}" + "".join(cells) + f"{wall:>10.1f}"
              + f"   first two-point [s]: {first}")


if __name__ == "__main__":
    main()
