"""The reproduction report: every paper study from a folder of runs, beside the paper.

:func:`write_report` reads ``<out>/runs/<id>/`` (``summary.json``, ``run.json``,
``timeseries.parquet``, ``events.json``, the run's PNGs) as written by
``railcosim reproduce``, scores them (:mod:`~railcosim.orchestrator.report.scoring`)
and writes ``<out>/report.md``, ``<out>/report.html`` (self-contained) and the
combined figures under ``<out>/figures/``. It reports what it finds: a missing or
failed run leaves "missing" cells and is named with its error; nothing is filled in.
"""

from __future__ import annotations

import json
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

from . import figures as rf
from . import paper_targets as pt
from .blocks import Bullets, Code, Document, Figure, Heading, Para, Table, render_markdown
from .files import atomic_write
from .html_page import render_html
from .scoring import (
    MAIN_FOR_SPIRAL,
    SETTLED_DRIFT,
    WORK,
    RunData,
    collect_runs,
    curvature_rows,
    drift,
    figures_of_merit,
    fmt,
    main_values,
    n_published,
    ordering_checks,
    pct,
    score,
    score_sentence,
    spiral_rows,
    status,
    target_rows,
)
from .stability_section import stability_blocks
from .wear_section import wear_blocks


def _secs(x: Any) -> str:
    return "—" if x is None else f"{float(x):.1f}"


RUN_PLOTS = (("lateral.png", "wheelset lateral excursions"),
             ("aoa.png", "wheelset angles of attack"),
             ("lateral_force.png", "leading outer wheel lateral force"),
             ("work.png", "contact work: leading outer wheel, front truck, vehicle"))


def _load_meta(out: Path, meta: Mapping[str, Any] | None) -> dict[str, Any]:
    """``meta`` or, when none is given, ``reproduce.json`` of the folder (or nothing)."""
    meta = dict(meta or {})
    if not meta and (out / "reproduce.json").is_file():
        try:
            meta = json.loads((out / "reproduce.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            meta = {}
    return meta


def _summary(doc: Document, runs: Mapping[str, RunData], meta: Mapping[str, Any],
             rows: Sequence[Any], checks: Sequence[Any]) -> None:
    """The summary: targets passed, ordering checks, runs found, the command's wall time,
    the targets missed."""
    passed, n, misses = score(rows, runs)
    n_hold = sum(c.ours == "holds" for c in checks)
    n_fail = sum(c.ours == "fails" for c in checks)
    failed = [r for r in runs.values() if not r.ok]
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
        score_sentence(passed, n, n_published(rows), bold=True)
        + (" (misprinted rows judged against the chosen consistent reading)." if n else "."),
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


def _tables_3_4(doc: Document, rows: Sequence[Any]) -> None:
    """Tables 3 and 4, one table per profile, and the misprints' readings."""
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


def _orderings(doc: Document, checks: Sequence[Any]) -> None:
    """The ordering checks."""
    doc.add(Heading("Ordering checks"))
    doc.add(Table(["check", "ours", "paper (chosen readings)", "our values"],
                  [[c.name, c.ours, c.paper, c.detail] for c in checks],
                  caption="n/a: a run needed for the check is missing or failed."))


def _curvature_study(doc: Document, runs: Mapping[str, RunData]) -> None:
    """The curvature study (no published numbers: figures in the paper)."""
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
                     fmt(v["work_steady"], WORK), fmt(v["work_peak"], WORK), status(r)])
    if crow:
        doc.add(Table(["run", "curve [deg]", "speed [ft/s]", "force steady [lb]",
                       "force peak [lb]", "increase", "work steady [ft*lb/ft]",
                       "work peak [ft*lb/ft]", "status"], crow))
    else:
        doc.add(Para("No curvature-study runs found (curvature_*)."))


def _spiral_study(doc: Document, runs: Mapping[str, RunData], out: Path) -> None:
    """The spiral-length study: its table and the peak force against spiral length."""
    doc.add(Heading("Spiral-length study"))
    srows, pts = [], []
    for ft, r in spiral_rows(runs):
        v = figures_of_merit(r.summary if r.ok else None)
        srows.append([r.run_id, "—" if ft is None else f"{ft:.0f}", fmt(v["force_steady"]),
                      fmt(v["force_peak"]),
                      pct(pt.percent_increase(v["force_steady"], v["force_peak"])),
                      status(r)])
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


def _comparison_panels(doc: Document, runs: Mapping[str, RunData], out: Path,
                       drawn: Collection[Path] = ()) -> None:
    """The three truck designs compared, one panel per profile."""
    doc.add(Heading("Truck designs compared, per profile"))
    for profile in pt.PROFILES:
        have = {t: runs[f"{t}_{profile}"].path for t in pt.TRUCKS if f"{t}_{profile}" in runs}
        path = rf.comparison_path(out, profile)
        fig = path if rf.already_drawn(path, drawn) else rf.comparison_panel(profile, have,
                                                                              path)
        if fig is None:
            doc.add(Para(f"{pt.PROFILE_LABEL[profile]}: no time histories to compare."))
        else:
            doc.add(Figure(fig.relative_to(out), f"{pt.PROFILE_LABEL[profile]}: conventional, "
                                                 "self-steered and forced-steered trucks"))


def _time_histories(doc: Document, runs: Mapping[str, RunData], out: Path) -> None:
    """The plots of each main run, as ``railcosim run`` wrote them."""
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


def _run_statistics(doc: Document, runs: Mapping[str, RunData],
                    meta: Mapping[str, Any]) -> None:
    """Steps, wall times, attempts and notes (resumed, worker died, not settled) per run."""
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
        worst = drift(r)
        if worst is not None and worst > SETTLED_DRIFT:
            notes.append(f"not settled: steady values still drifting {100 * worst:.1f} % "
                         "per 0.5 s")
        stat_rows.append([rid, status(r), str(st.get("accepted", "—")),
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


def _failed_runs(doc: Document, runs: Mapping[str, RunData]) -> None:
    """Each failed run with its error (nothing when every run completed)."""
    failed = [r for r in runs.values() if not r.ok]
    if failed:
        doc.add(Heading("Failed runs"))
        for r in failed:
            died = " (its worker died; retried once, then given up)" if (
                r.record or {}).get("worker_died") else ""
            doc.add(Para(f"**{r.run_id}**{died}:"), Code(r.error or "no error text"))


def build_document(out_dir: Path, *, runs: Mapping[str, RunData] | None = None,
                   meta: Mapping[str, Any] | None = None,
                   drawn: Collection[Path] = ()) -> Document:
    """The report of the runs in ``out_dir`` (figures written to ``out_dir/figures``;
    those in ``drawn`` were drawn for it already and are not drawn again)."""
    out = Path(out_dir)
    runs = collect_runs(out) if runs is None else runs
    meta = _load_meta(out, meta)
    doc = Document("railcosim: reproduction of the paper's curve-entry studies")
    values = main_values(runs)
    rows = target_rows(values)
    checks = ordering_checks(values)
    _summary(doc, runs, meta, rows, checks)
    _tables_3_4(doc, rows)
    _orderings(doc, checks)
    doc.add(*stability_blocks(out))  # linear stability (docs/model.md §5)
    doc.add(*wear_blocks(out, runs, drawn))  # wear and RCF indices (docs/model.md §2.6)
    _curvature_study(doc, runs)
    _spiral_study(doc, runs, out)
    _comparison_panels(doc, runs, out, drawn)
    _time_histories(doc, runs, out)
    _run_statistics(doc, runs, meta)
    _failed_runs(doc, runs)
    return doc


def write_report(out_dir: Path, *, runs: Mapping[str, RunData] | None = None,
                 meta: Mapping[str, Any] | None = None,
                 drawn: Collection[Path] = ()) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir``; returns their paths
    (``drawn``: figures drawn for this report already, :func:`build_document`)."""
    out = Path(out_dir)
    doc = build_document(out, runs=runs, meta=meta, drawn=drawn)
    md = render_markdown(doc)
    page = render_html(doc, out)
    p_md = atomic_write(out / "report.md", lambda p: p.write_text(md, encoding="utf-8"))
    p_html = atomic_write(out / "report.html", lambda p: p.write_text(page, encoding="utf-8"))
    return p_md, p_html
