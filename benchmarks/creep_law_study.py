"""The paper's six main runs with each creep law (docs/calibration.md, "Creep law").

Runs ``scenarios/paper/{conventional,self_steered,forced_steered}_{new_aar,heumann}.toml``
by co-simulation with ``[contact] creep_law = "kalker_cubic"`` and ``"fastsim"``
(two worker processes), and prints a markdown table of the leading outer wheel's
steady and peak lateral force [lb] and contact work [ft*lb/ft] beside the paper's
(Tables 3 and 4), and the fastsim / cubic wall-time ratio per run. Needs the
built FMUs (``make build``).

Run: ``.venv/bin/python benchmarks/creep_law_study.py`` (12 runs, about 10 min on a
quiet 2-core machine).
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor

from railcosim.orchestrator.report.paper_targets import (
    PROFILES,
    TRUCKS,
    n_to_lb,
    paper_row,
    work_si_to_paper,
)
from railcosim.orchestrator.study.locations import paper_dir
from railcosim.orchestrator.study.runner import run_scenario
from railcosim.orchestrator.study.scenario import load_scenario

LAWS = ("kalker_cubic", "fastsim")


def one(job: tuple[str, str, str]) -> dict:
    truck, profile, law = job
    sc = load_scenario(paper_dir() / f"{truck}_{profile}.toml",
                       {"contact.creep_law": law})
    t0 = time.perf_counter()
    res = run_scenario(sc)
    lo = res.summary["leading_outer_wheel"]
    return dict(truck=truck, profile=profile, law=law, wall=time.perf_counter() - t0,
                complete=res.complete, Ys=n_to_lb(lo["lateral_force_steady_N"]),
                Yp=n_to_lb(lo["lateral_force_peak_N"]),
                Ws=work_si_to_paper(lo["work_steady_J_per_m"]),
                Wp=work_si_to_paper(lo["work_peak_J_per_m"]))


def main() -> None:
    jobs = [(t, p, law) for p in PROFILES for t in TRUCKS for law in LAWS]
    with ProcessPoolExecutor(max_workers=2) as pool:
        res = {(r["truck"], r["profile"], r["law"]): r for r in pool.map(one, jobs)}
    print("| run | paper Y steady/peak [lb] | cubic | fastsim | paper W steady/peak "
          "[ft·lb/ft] | cubic | fastsim | fastsim/cubic wall |")
    print("|---|---|---|---|---|---|---|---|")
    for p in PROFILES:
        for t in TRUCKS:
            c, f = res[(t, p, "kalker_cubic")], res[(t, p, "fastsim")]
            py = paper_row(t, p, "flanging_wheel_lateral_force")
            pw = paper_row(t, p, "flanging_wheel_work")
            flag = "" if c["complete"] and f["complete"] else " (incomplete)"
            print(f"| {t} {p}{flag} | {py.steady:.0f}/{py.peak:.0f} | {c['Ys']:.0f}/{c['Yp']:.0f}"
                  f" | {f['Ys']:.0f}/{f['Yp']:.0f} | {pw.steady:.0f}/{pw.peak:.0f} | "
                  f"{c['Ws']:.1f}/{c['Wp']:.1f} | {f['Ws']:.1f}/{f['Wp']:.1f} | "
                  f"{f['wall'] / c['wall']:.2f} |")


if __name__ == "__main__":
    main()
