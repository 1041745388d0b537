"""The reproduction report: every paper study from a folder of runs, beside the paper.

:func:`write_report` reads ``<out>/runs/<id>/`` (``summary.json``, ``run.json``,
``timeseries.parquet``, ``events.json``, the run's PNGs) as written by
``railcosim reproduce`` and writes ``<out>/report.md``, ``<out>/report.html``
(self-contained) and the combined figures under ``<out>/figures/``. It reports
what it finds: a missing or failed run leaves "missing" cells and is named
with its error; nothing is filled in.

Runs are recognised by id (the scenario file stem of ``scenarios/paper/``):
``<truck>_<profile>`` for the main comparison, ``curvature_*`` for the
curvature study, ``spiral_*`` (plus ``conventional_new_aar`` as its 150 ft
point) for the spiral-length study.

Figures of merit (summary.json, SI) -> the paper's units: force N -> lb,
work J/m -> ft*lb/ft (both / 4.4482216152605). The flanging wheel is the
leading outer wheel. Targets, misprints and the readings judged:
:mod:`~railcosim.orchestrator.paper_targets`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import paper_targets as pt
from .blocks import Bullets, Code, Document, Figure, Heading, Para, Table, render_markdown

FORCE, WORK = pt.QUANTITIES
MAIN_SPIRAL_FT = 150.0
MAIN_DEGREES = 10.0
MAIN_FOR_SPIRAL = "conventional_new_aar"  #: its 150 ft point when no spiral_* run has one
#: relative drift of a steady value per 0.5 s above which a run is reported not settled
SETTLED_DRIFT = 0.005


@dataclass
class RunData:
    """What one run folder holds (``summary``/``record`` None when absent or invalid)."""

    run_id: str
    path: Path
    summary: dict | None
    record: dict | None

    @property
    def ok(self) -> bool:
        return bool(self.summary and self.summary.get("complete")) and (
            self.record is None or self.record.get("status") == "ok")

    def info(self, key: str) -> Any:
        """A defining value (spiral length, radius, speed...) from the summary or the record."""
        if self.summary and self.summary.get(key) is not None:
            return self.summary[key]
        return ((self.record or {}).get("scenario") or {}).get(key)

    @property
    def error(self) -> str | None:
        if self.record and self.record.get("error"):
            return str(self.record["error"])
        if self.summary and self.summary.get("error"):
            return str(self.summary["error"])
        if self.summary is None:
            return "no valid summary.json"
        return None


# ---------------------------------------------------------------------- collecting
def collect_runs(out_dir: Path) -> dict[str, RunData]:
    """Every run folder under ``out_dir/runs``, by id."""
    from ..study.sweep import read_record, read_summary

    runs = {}
    base = Path(out_dir) / "runs"
    if base.is_dir():
        for d in sorted(p for p in base.iterdir() if p.is_dir()):
            runs[d.name] = RunData(d.name, d, read_summary(d), read_record(d))
    return runs


def degrees_of_curvature(radius_m: float | None) -> float | None:
    """Degrees of curvature, 100 ft chord: D = 2 asin(50 ft / R) [deg]."""
    if radius_m is None or radius_m <= 0:
        return None
    x = 50 * pt.FT_M / radius_m
    return math.degrees(2 * math.asin(x)) if x <= 1 else None


def figures_of_merit(summary: Mapping[str, Any] | None) -> dict[str, float | None]:
    """Leading outer wheel values in the paper's units (None where absent)."""
    lo = (summary or {}).get("leading_outer_wheel") or {}
    return {
        "force_steady": pt.n_to_lb(lo.get("lateral_force_steady_N")),
        "force_peak": pt.n_to_lb(lo.get("lateral_force_peak_N")),
        "work_steady": pt.work_si_to_paper(lo.get("work_steady_J_per_m")),
        "work_peak": pt.work_si_to_paper(lo.get("work_peak_J_per_m")),
    }


def main_values(runs: Mapping[str, RunData]) -> dict[tuple[str, str], dict[str, float | None]]:
    """(truck, profile) -> figures of merit [lb, ft*lb/ft]; all None for a missing run.

    A run that stopped early gives no values (an incomplete run's "steady" is
    not the paper's steady state).
    """
    out = {}
    for truck in pt.TRUCKS:
        for profile in pt.PROFILES:
            r = runs.get(f"{truck}_{profile}")
            out[(truck, profile)] = figures_of_merit(r.summary if r and r.ok else None)
    return out


# ---------------------------------------------------------------------- comparisons
@dataclass
class TargetRow:
    """One printed row of Tables 3/4 against our value (or a reading of a misprint)."""

    truck: str
    profile: str
    quantity: str
    label: str  #: "as printed", or the reading's label
    ours_steady: float | None
    ours_peak: float | None
    paper_steady: float
    paper_peak: float
    paper_increase: float
    judged: bool  #: counts among the 24 targets
    misprint: bool = False

    @property
    def diff_steady(self) -> float | None:
        return pt.percent_difference(self.ours_steady, self.paper_steady)

    @property
    def diff_peak(self) -> float | None:
        return pt.percent_difference(self.ours_peak, self.paper_peak)

    @property
    def ours_increase(self) -> float | None:
        return pt.percent_increase(self.ours_steady, self.ours_peak)

    def verdict(self, which: str) -> str:
        ours = self.ours_steady if which == "steady" else self.ours_peak
        paper = self.paper_steady if which == "steady" else self.paper_peak
        ok = pt.within_tolerance(ours, paper)
        return "missing" if ok is None else ("pass" if ok else "FAIL")


def target_rows(values: Mapping[tuple[str, str], Mapping[str, float | None]]) -> list[TargetRow]:
    """Every row of Tables 3/4, a misprinted row followed by its readings."""
    rows = []
    for paper in pt.PAPER_TABLE:
        v = values.get((paper.truck, paper.profile), {})
        q = "force" if paper.quantity == FORCE else "work"
        s, p = v.get(f"{q}_steady"), v.get(f"{q}_peak")
        readings = pt.MISPRINT_READINGS.get(paper.key, ())
        rows.append(TargetRow(paper.truck, paper.profile, paper.quantity, "as printed", s, p,
                              paper.steady, paper.peak, paper.percent_increase,
                              judged=not readings, misprint=bool(readings)))
        for r in readings:
            rows.append(TargetRow(paper.truck, paper.profile, paper.quantity,
                                  r.label + (" (chosen)" if r.chosen else ""), s, p,
                                  r.steady, r.peak, paper.percent_increase, judged=r.chosen))
    return rows


def _absence(run_id: str, runs: Mapping[str, RunData] | None) -> str:
    """Why a main run gives no values: not run, or failed with its error."""
    if runs is None:
        return f"run `{run_id}` missing or failed"
    r = runs.get(run_id)
    if r is None:
        return f"run `{run_id}` not run"
    err = (r.error or "no error text").strip().splitlines()[0]
    if len(err) > 300:
        err = err[:300] + " … (full text under Failed runs)"
    return f"run `{run_id}` failed: {err}"


def score(rows: Sequence[TargetRow], runs: Mapping[str, RunData] | None = None
          ) -> tuple[int, int, list[str]]:
    """(passed, judged, misses): the 24 numbers within 20 %, each miss in words."""
    passed, n, misses = 0, 0, []
    for r in rows:
        if not r.judged:
            continue
        what = (f"{pt.TRUCK_LABEL[r.truck]}, {pt.PROFILE_LABEL[r.profile]}, "
                f"{pt.QUANTITY_LABEL[r.quantity]}")
        missing = []
        for which in ("steady", "peak"):
            n += 1
            v = r.verdict(which)
            ours = r.ours_steady if which == "steady" else r.ours_peak
            paper = r.paper_steady if which == "steady" else r.paper_peak
            d = r.diff_steady if which == "steady" else r.diff_peak
            if v == "pass":
                passed += 1
            elif v == "missing":
                missing.append(which)
            else:
                misses.append(f"{what}, {which}: ours {fmt(ours, r.quantity)} vs paper "
                              f"{fmt(paper, r.quantity)} {pt.UNIT[r.quantity]} ({pct(d)})")
        if missing:
            misses.append(f"{what}, {' and '.join(missing)}: no value "
                          f"({_absence(f'{r.truck}_{r.profile}', runs)})")
    return passed, n, misses


@dataclass
class Check:
    name: str
    ours: str  #: "holds", "fails" or "n/a"
    paper: str
    detail: str


def _chain(vals: Sequence[float | None]) -> str:
    if any(v is None for v in vals):
        return "n/a"
    return "holds" if all(a < b for a, b in zip(vals, vals[1:], strict=False)) else "fails"


def _paper_values() -> dict[tuple[str, str], dict[str, float]]:
    out: dict[tuple[str, str], dict[str, float]] = {}
    for row in pt.PAPER_TABLE:
        s, p = pt.judged_values(row)
        q = "force" if row.quantity == FORCE else "work"
        out.setdefault((row.truck, row.profile), {}).update({f"{q}_steady": s, f"{q}_peak": p})
    return out


def ordering_checks(values: Mapping[tuple[str, str], Mapping[str, float | None]]) -> list[Check]:
    """The paper's orderings (issue 6 targets), on our values and on the paper's own.

    forced < self-steered < conventional for steady and peak force and work on
    each profile; Heumann work below new AAR for each truck (steady and peak);
    forced-steered has the largest percent increase (force and work, each profile).
    """
    paper = _paper_values()
    order = ("forced_steered", "self_steered", "conventional")
    checks = []

    def both(fn) -> tuple[str, str, str]:
        ours, detail = fn(values)
        return ours, fn(paper)[0], detail

    for profile in pt.PROFILES:
        for key, what in (("force_steady", "steady force"), ("force_peak", "peak force"),
                          ("work_steady", "steady work"), ("work_peak", "peak work")):
            def f(vals, profile=profile, key=key):
                seq = [vals.get((t, profile), {}).get(key) for t in order]
                q = FORCE if "force" in key else WORK
                text = f"{_short(order[0])} {fmt(seq[0], q)}"
                for i in range(1, len(order)):
                    text += f" {_rel(seq[i - 1], seq[i])} {_short(order[i])} {fmt(seq[i], q)}"
                return _chain(seq), text
            ours, pap, detail = both(f)
            checks.append(Check(f"{pt.PROFILE_LABEL[profile]}: {what} forced < self-steered < "
                                "conventional", ours, pap, detail))
    for truck in pt.TRUCKS:
        for key, what in (("work_steady", "steady"), ("work_peak", "peak")):
            def g(vals, truck=truck, key=key):
                h = vals.get((truck, "heumann"), {}).get(key)
                a = vals.get((truck, "new_aar"), {}).get(key)
                return _chain([h, a]), (f"Heumann {fmt(h, WORK)} {_rel(h, a)} new AAR "
                                        f"{fmt(a, WORK)}")
            ours, pap, detail = both(g)
            checks.append(Check(f"{pt.TRUCK_LABEL[truck]}: {what} work Heumann < new AAR",
                                ours, pap, detail))
    for profile in pt.PROFILES:
        for q, what in (("force", "force"), ("work", "work")):
            def h(vals, profile=profile, q=q):
                inc = {t: pt.percent_increase(vals.get((t, profile), {}).get(f"{q}_steady"),
                                              vals.get((t, profile), {}).get(f"{q}_peak"))
                       for t in order}
                if any(v is None for v in inc.values()):
                    res = "n/a"
                else:
                    others = [inc[t] for t in order[1:]]
                    res = "holds" if inc["forced_steered"] > max(others) else "fails"
                return res, ", ".join(f"{_short(t)} {pct(v)}" for t, v in inc.items())
            ours, pap, detail = both(h)
            checks.append(Check(f"{pt.PROFILE_LABEL[profile]}: forced-steered has the largest "
                                f"percent increase of {what}", ours, pap, detail))
    return checks


def _rel(a: float | None, b: float | None) -> str:
    """The relation of two values as shown in a check's detail."""
    if a is None or b is None:
        return "?"
    return "<" if a < b else ">="


def _short(truck: str) -> str:
    return {"conventional": "conv", "self_steered": "self", "forced_steered": "forced"}[truck]


# ---------------------------------------------------------------------- formatting
def fmt(x: float | None, quantity: str = FORCE) -> str:
    if x is None:
        return "missing"
    return f"{x:.0f}" if quantity == FORCE else f"{x:.1f}"


def pct(x: float | None) -> str:
    return "n/a" if x is None else f"{x:+.1f}%"


def _secs(x: Any) -> str:
    return "—" if x is None else f"{float(x):.1f}"


# ---------------------------------------------------------------------- studies
def curvature_rows(runs: Mapping[str, RunData]) -> list[tuple[float | None, RunData]]:
    rows = []
    for rid, r in runs.items():
        if rid.startswith("curvature_"):
            rows.append((degrees_of_curvature(r.info("curve_radius_m")), r))
    return sorted(rows, key=lambda x: (x[0] is None, x[0] or 0.0, x[1].run_id))


def spiral_rows(runs: Mapping[str, RunData]) -> list[tuple[float | None, RunData]]:
    rows = []
    for rid, r in runs.items():
        if rid.startswith("spiral_"):
            length = r.info("spiral_length_m")
            rows.append((None if length is None else length / pt.FT_M, r))
    main = runs.get(MAIN_FOR_SPIRAL)
    has_150 = any(ft is not None and abs(ft - MAIN_SPIRAL_FT) < 0.5 for ft, _ in rows)
    if main is not None and not has_150:  # the main run is the study's 150 ft point
        length, deg = main.info("spiral_length_m"), degrees_of_curvature(
            main.info("curve_radius_m"))
        if length is not None and deg is not None and \
                abs(length / pt.FT_M - MAIN_SPIRAL_FT) < 0.5 and abs(deg - MAIN_DEGREES) < 0.05:
            rows.append((length / pt.FT_M, main))
    return sorted(rows, key=lambda x: (x[0] is None, x[0] or 0.0, x[1].run_id))


# ---------------------------------------------------------------------- the document
RUN_PLOTS = (("lateral.png", "wheelset lateral excursions"),
             ("aoa.png", "wheelset angles of attack"),
             ("lateral_force.png", "leading outer wheel lateral force"),
             ("work.png", "contact work: leading outer wheel, front truck, vehicle"))


def build_document(out_dir: Path, *, runs: Mapping[str, RunData] | None = None,
                   meta: Mapping[str, Any] | None = None) -> Document:
    """The report of the runs in ``out_dir`` (figures written to ``out_dir/figures``)."""
    from . import figures as rf

    out = Path(out_dir)
    runs = collect_runs(out) if runs is None else runs
    meta = dict(meta or {})
    if not meta and (out / "reproduce.json").is_file():
        try:
            meta = json.loads((out / "reproduce.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            meta = {}
    doc = Document("railcosim: reproduction of the paper's curve-entry studies")
    values = main_values(runs)
    rows = target_rows(values)
    passed, n, misses = score(rows, runs)
    checks = ordering_checks(values)
    n_hold = sum(c.ours == "holds" for c in checks)
    n_fail = sum(c.ours == "fails" for c in checks)
    failed = [r for r in runs.values() if not r.ok]

    # -- summary
    doc.add(Heading("Summary"))
    csv_status, csv_problems = pt.cross_check_csv()
    csv_text = {"identical": "identical to the project's separate copy of the targets "
                             "(targets_tables_3_4.csv)",
                "absent": "the project's separate copy of the targets (targets_tables_3_4.csv) "
                          "is not present, so the encoded values were not cross-checked",
                "differs": "DIFFERENT from the project's separate copy of the targets "
                           "(targets_tables_3_4.csv): "
                           + "; ".join(csv_problems)}[csv_status]
    doc.add(Bullets([
        f"**{passed} of {n}** published numbers of Tables 3 and 4 reproduced within "
        f"{pt.PASS_TOLERANCE:.0%} (misprinted rows judged against the chosen consistent "
        "reading).",
        f"**{n_hold} of {len(checks)}** ordering checks hold on our results ({n_fail} fail, "
        f"{len(checks) - n_hold - n_fail} cannot be checked for want of a run).",
        f"{len(runs)} run(s) found, {len(runs) - len(failed)} complete, "
        f"{len(failed)} failed or incomplete"
        + (": " + ", ".join(r.run_id for r in failed) if failed else "") + ".",
        f"Paper values: encoded in `orchestrator/report/paper_targets.py`, {csv_text}.",
    ]))
    if meta.get("elapsed_s") is not None:
        kept = meta.get("kept") or []
        doc.add(Para(f"Total wall time of `railcosim reproduce`: **{meta['elapsed_s']:.1f} s** "
                     f"({meta.get('cluster', 'cluster not recorded')})"
                     + (f"; {len(kept)} run(s) were kept from an earlier invocation and not "
                        "run again, so this is not the time of the whole study" if kept else "")
                     + "."))
    if misses:
        doc.add(Para("**Targets missed** (stated plainly; none is hidden):"), Bullets(misses))

    # -- tables 3 and 4
    doc.add(Heading("Tables 3 and 4: flanging-wheel lateral force and contact work"))
    doc.add(Para("Flanging wheel = leading outer wheel (wheelset 1, outer rail). 150 ft "
                 "spiral into a 10 deg curve at 45 ft/s. Force in lb, work in ft*lb/ft; ours "
                 "converted from the SI summary (/ 4.4482216152605). Diff = (ours - paper) / "
                 "paper; increase = (peak - steady) / steady. Pass within 20 %. Rows marked "
                 "† are misprinted in the paper (docs/reproduce.md, \"The two misprints\"; "
                 "orchestrator/report/paper_targets.py): the printed row is shown but "
                 "not judged; the chosen consistent reading is judged, the other one shown."))
    for profile in pt.PROFILES:
        table_rows = []
        for r in rows:
            if r.profile != profile:
                continue
            printed = r.label == "as printed"
            mark = "†" if r.misprint else ""
            judged = r.judged
            table_rows.append([
                (pt.TRUCK_LABEL[r.truck] if printed else "  reading: " + r.label),
                pt.QUANTITY_LABEL[r.quantity] + mark if printed else "",
                fmt(r.ours_steady, r.quantity), fmt(r.paper_steady, r.quantity) + mark,
                pct(r.diff_steady),
                fmt(r.ours_peak, r.quantity), fmt(r.paper_peak, r.quantity) + mark,
                pct(r.diff_peak),
                pct(r.ours_increase), f"{r.paper_increase:+.0f}%",
                r.verdict("steady") if judged else "not judged",
                r.verdict("peak") if judged else "not judged",
            ])
        doc.add(Heading(f"{pt.PROFILE_LABEL[profile]} profile", 3), Table(
            ["truck", "quantity", "steady ours", "steady paper", "diff", "peak ours",
             "peak paper", "diff", "increase ours", "increase paper", "steady", "peak"],
            table_rows))
    doc.add(Para("† Misprints and their consistent readings (steady / peak):"), Bullets([
        f"{pt.TRUCK_LABEL[k[0]]}, {pt.PROFILE_LABEL[k[1]]}, {pt.QUANTITY_LABEL[k[2]]}: "
        + "; ".join(f"{r.label}{' (chosen)' if r.chosen else ''}: {r.steady:.0f} / "
                    f"{r.peak:.0f} lb, {r.why}" for r in rs)
        for k, rs in pt.MISPRINT_READINGS.items()]))

    # -- orderings
    doc.add(Heading("Ordering checks"))
    doc.add(Table(["check", "ours", "paper (chosen readings)", "our values"],
                  [[c.name, c.ours, c.paper, c.detail] for c in checks],
                  caption="n/a: a run needed for the check is missing or failed."))

    from .stability_section import stability_blocks  # -- linear stability (model.md §5)

    doc.add(*stability_blocks(out))

    # -- curvature study
    doc.add(Heading("Curvature study"))
    doc.add(Para("Conventional truck, new AAR wheels, 150 ft spiral, each curve at its "
                 "balance speed (6 in superelevation). Leading outer wheel. The paper gives "
                 "this study as figures; there are no published numbers to compare."))
    crow = []
    for deg, r in curvature_rows(runs):
        v = figures_of_merit(r.summary if r.ok else None)
        speed = r.info("speed_m_s")
        crow.append([r.run_id, "—" if deg is None else f"{deg:.2f}",
                     "—" if speed is None else f"{speed / pt.FT_M:.1f}",
                     fmt(v["force_steady"]), fmt(v["force_peak"]),
                     pct(pt.percent_increase(v["force_steady"], v["force_peak"])),
                     fmt(v["work_steady"], WORK), fmt(v["work_peak"], WORK),
                     "ok" if r.ok else "failed"])
    if crow:
        doc.add(Table(["run", "curve [deg]", "speed [ft/s]", "force steady [lb]",
                       "force peak [lb]", "increase", "work steady [ft*lb/ft]",
                       "work peak [ft*lb/ft]", "status"], crow))
    else:
        doc.add(Para("No curvature-study runs found (curvature_*)."))

    # -- spiral study
    doc.add(Heading("Spiral-length study"))
    srows, pts = [], []
    for ft, r in spiral_rows(runs):
        v = figures_of_merit(r.summary if r.ok else None)
        srows.append([r.run_id, "—" if ft is None else f"{ft:.0f}", fmt(v["force_steady"]),
                      fmt(v["force_peak"]),
                      pct(pt.percent_increase(v["force_steady"], v["force_peak"])),
                      "ok" if r.ok else "failed"])
        if ft is not None:
            pts.append((ft, v["force_peak"], v["force_steady"]))
    if srows:
        doc.add(Table(["run", "spiral [ft]", "force steady [lb]", "force peak [lb]",
                       "increase", "status"], srows,
                      caption="Conventional truck, new AAR wheels, 10 deg curve at 45 ft/s"
                      + ("; the 150 ft point is the main run conventional_new_aar."
                         if any(r.run_id == MAIN_FOR_SPIRAL for _, r in spiral_rows(runs))
                         else ".")))
        fig = rf.spiral_plot(pts, out / "figures" / "spiral_study.png")
        if fig is not None:
            doc.add(Figure(fig.relative_to(out), "Peak (and steady) flanging-wheel lateral "
                                                 "force against spiral length"))
    else:
        doc.add(Para("No spiral-length runs found (spiral_*)."))

    # -- comparison panels
    doc.add(Heading("Truck designs compared, per profile"))
    for profile in pt.PROFILES:
        have = {t: runs[f"{t}_{profile}"].path for t in pt.TRUCKS if f"{t}_{profile}" in runs}
        fig = rf.comparison_panel(profile, have, out / "figures" / f"comparison_{profile}.png")
        if fig is None:
            doc.add(Para(f"{pt.PROFILE_LABEL[profile]}: no time histories to compare."))
        else:
            doc.add(Figure(fig.relative_to(out), f"{pt.PROFILE_LABEL[profile]}: conventional, "
                                                 "self-steered and forced-steered trucks"))

    # -- time histories of the main runs
    doc.add(Heading("Time histories of the main runs"))
    doc.add(Para("Per run, as written by `railcosim run` (SI, contact-mode changes dotted)."))
    for truck in pt.TRUCKS:
        for profile in pt.PROFILES:
            rid = f"{truck}_{profile}"
            r = runs.get(rid)
            doc.add(Heading(f"{pt.TRUCK_LABEL[truck]}, {pt.PROFILE_LABEL[profile]} ({rid})", 3))
            if r is None:
                doc.add(Para("not run"))
                continue
            if not r.ok:
                doc.add(Para(f"**FAILED**: {r.error}"))
            shown = False
            for fname, what in RUN_PLOTS:
                if (r.path / fname).is_file():
                    doc.add(Figure((r.path / fname).relative_to(out), f"{rid}: {what}"))
                    shown = True
            if not shown:
                doc.add(Para("no plots were written for this run"))

    # -- run statistics
    doc.add(Heading("Run statistics"))
    stat_rows, total_run, total_task = [], 0.0, 0.0
    for rid, r in runs.items():
        s = r.summary or {}
        st = s.get("steps") or {}
        rec = r.record or {}
        total_run += float(s.get("wall_time_s") or 0.0)
        total_task += float(rec.get("wall_time_s") or 0.0)
        notes = []
        if rec.get("resumed"):
            notes.append("kept from an earlier invocation")
        if rec.get("worker_died"):
            notes.append("worker died")
        lo = s.get("leading_outer_wheel") or {}
        drifts = [lo.get("lateral_force_steady_drift"), lo.get("work_steady_drift")]
        worst = max((abs(d) for d in drifts if d is not None), default=None)
        if worst is not None and worst > SETTLED_DRIFT:
            notes.append(f"not settled: steady values still drifting {100 * worst:.1f} % "
                         "per 0.5 s")
        stat_rows.append([rid, "ok" if r.ok else "failed", str(st.get("accepted", "—")),
                          str(st.get("rejected", "—")), str(st.get("mode_changes", "—")),
                          "—" if r.info("t_end_s") is None else f"{r.info('t_end_s'):.2f}",
                          _secs(s.get("wall_time_s")),
                          _secs(rec.get("wall_time_s")),
                          "—" if s.get("real_time_factor") is None
                          else f"{s['real_time_factor']:.3f}",
                          str(rec.get("attempts", "—")), "; ".join(notes)])
    doc.add(Table(["run", "status", "steps", "rejected", "mode changes", "t_end [s]",
                   "run wall [s]", "task wall [s]", "real-time factor", "attempts", "notes"],
                  stat_rows,
                  caption=f"A run is flagged not settled when its leading outer wheel's steady "
                          f"force or work (mean over the last 0.5 s) differs from the mean over "
                          f"the 0.5 s before by more than {100 * SETTLED_DRIFT:g} %. "
                          f"Sum of run wall times {total_run:.1f} s (master loop), "
                          f"{total_task:.1f} s (whole task incl. loading and writing)."
                          + (f" Total wall time of the command: {meta['elapsed_s']:.1f} s."
                             if meta.get("elapsed_s") is not None else "")))
    if failed:
        doc.add(Heading("Failed runs"))
        for r in failed:
            died = " (its worker died; retried once, then given up)" if (
                r.record or {}).get("worker_died") else ""
            doc.add(Para(f"**{r.run_id}**{died}:"), Code(r.error or "no error text"))
    return doc


def write_report(out_dir: Path, *, runs: Mapping[str, RunData] | None = None,
                 meta: Mapping[str, Any] | None = None) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir``; returns their paths."""
    from .html_page import render_html
    from .results import _atomic_write

    out = Path(out_dir)
    doc = build_document(out, runs=runs, meta=meta)
    md = render_markdown(doc)
    page = render_html(doc, out)
    p_md = _atomic_write(out / "report.md", lambda p: p.write_text(md, encoding="utf-8"))
    p_html = _atomic_write(out / "report.html", lambda p: p.write_text(page, encoding="utf-8"))
    return p_md, p_html
