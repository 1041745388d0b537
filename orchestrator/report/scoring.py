"""Scoring a folder of runs against the paper: figures of merit, Tables 3/4, orderings.

:func:`collect_runs` reads ``<out>/runs/<id>/`` (``summary.json``, ``run.json``) as
written by ``railcosim reproduce``; :func:`main_values` takes the leading outer
wheel's figures of merit of the main runs in the paper's units, :func:`target_rows`
sets them beside every printed row of Tables 3 and 4 (a misprinted row followed by
its readings), :func:`score` counts the numbers within 20 % and
:func:`ordering_checks` tests the paper's orderings on our values and on its own.
A missing or failed run gives "missing" values and is named with its error;
nothing is filled in. The document built from these is
:mod:`~railcosim.orchestrator.report.document`.

Runs are recognised by id (the scenario file stem of ``scenarios/paper/``):
``<truck>_<profile>`` for the main comparison, ``curvature_*`` for the
curvature study, ``spiral_*`` (plus ``conventional_new_aar`` as its 150 ft
point) for the spiral-length study.

Figures of merit (summary.json, SI) -> the paper's units: force N -> lb,
work J/m -> ft*lb/ft (both / 4.4482216152605). The flanging wheel is the
leading outer wheel. Targets, misprints and the readings judged:
:mod:`~railcosim.orchestrator.report.paper_targets`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import paper_targets as pt
from .run_folder import read_record, read_summary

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


def n_published(rows: Sequence[TargetRow]) -> int:
    """How many published numbers are judged (steady and peak of each judged row: 24)."""
    return 2 * sum(r.judged for r in rows)


def score(rows: Sequence[TargetRow], runs: Mapping[str, RunData] | None = None
          ) -> tuple[int, int, list[str]]:
    """(passed, compared, misses): of the judged numbers that have a value of ours
    (``compared``, at most :func:`n_published`), those within 20 %; each miss and each
    number without a value in words."""
    passed, n, misses = 0, 0, []
    for r in rows:
        if not r.judged:
            continue
        what = (f"{pt.TRUCK_LABEL[r.truck]}, {pt.PROFILE_LABEL[r.profile]}, "
                f"{pt.QUANTITY_LABEL[r.quantity]}")
        missing = []
        for which in ("steady", "peak"):
            v = r.verdict(which)
            n += v != "missing"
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


def score_sentence(passed: int, compared: int, total: int, bold: bool = False) -> str:
    """The score in words: ``k of n`` counts only the numbers compared, and says how
    many of the ``total`` published ones had no run (none: says so, no fraction)."""
    if compared == 0:
        return (f"None of the {total} published numbers of Tables 3 and 4 compared: no "
                "main-comparison run (<truck>_<profile>) has results")
    k_of_n = f"**{passed} of {compared}**" if bold else f"{passed} of {compared}"
    rest = ("" if compared == total else
            f" ({total - compared} of the {total} published numbers not compared: their "
            "runs are missing or failed)")
    return (f"{k_of_n} {'published' if compared == total else 'compared'} numbers of Tables "
            f"3 and 4 within {pt.PASS_TOLERANCE:.0%}{rest}")


def drift(run: RunData) -> float | None:
    """The larger relative drift of the leading outer wheel's steady force and work per
    0.5 s (summary.json's ``*_steady_drift``), or None when the summary has neither."""
    lo = (run.summary or {}).get("leading_outer_wheel") or {}
    drifts = [lo.get("lateral_force_steady_drift"), lo.get("work_steady_drift")]
    return max((abs(d) for d in drifts if d is not None), default=None)


def status(run: RunData) -> str:
    """A run's status, the same in every table of the report: ``failed`` (missing,
    incomplete or failed), ``not settled`` (complete, but :func:`drift` above
    :data:`SETTLED_DRIFT`) or ``ok``."""
    if not run.ok:
        return "failed"
    d = drift(run)
    return "not settled" if d is not None and d > SETTLED_DRIFT else "ok"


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
