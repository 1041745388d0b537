"""The report's wear and RCF section: the six main runs ranked, one panel per run.

From each run's ``summary.json`` ``wear`` block and the ``wear.*`` columns of its
``timeseries.parquet`` (:mod:`.wear_results`, model.md §2.6): a table of the three
truck designs on the two profiles, the leading outer wheel's contact work, USFD
wear rate and WLRM RCF damage (tread and flange patch, steady and peak), each with
its rank among the six, beside the rank of the paper's published contact work. The
paper publishes no wear or RCF numbers, so only rankings are compared. Then one
figure per run (``figures/wear_<run>.png``): tread and flange wear rate and RCF
damage of the leading outer wheel against time, wheelset 1's contact-mode changes
dotted. Wear rates are shown in the USFD function's published unit,
ug/(m.mm^2), beside its coefficients (SI on the second axis).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import paper_targets as pt
from .blocks import Figure, Heading, Para, Table
from .figures import mode_change_times
from .files import atomic_write
from .plots import second_axis
from .wear import UG_PER_M_MM2

PATCHES = ("tread", "flange")
#: per case, the (label, summary key) of the ranked figures of the leading outer wheel
RANKED = (("wear rate", "wear_rate"), ("RCF damage", "rcf_damage"))


def lead_wear(summary: Mapping[str, Any] | None) -> dict | None:
    """The leading outer wheel's ``wear`` entry of a summary (None without one)."""
    w = (summary or {}).get("wear") or {}
    return w.get("leading_outer_wheel")


def ranks(values: Sequence[float | None]) -> list[int | None]:
    """1 for the smallest value, ties sharing the lower rank; None stays None."""
    have = sorted(v for v in values if v is not None)
    return [None if v is None else 1 + have.index(v) for v in values]


def _cases() -> list[tuple[str, str]]:
    return [(t, p) for p in pt.PROFILES for t in pt.TRUCKS]


def ranking_table(runs: Mapping[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the six-case ranking table (leading outer wheel)."""
    cases = _cases()
    cols: dict[str, list[float | None]] = {}
    paper_work = {}
    for truck, profile in cases:
        paper_work[(truck, profile)] = pt.judged_values(
            pt.paper_row(truck, profile, "flanging_wheel_work"))
    for which in ("steady", "peak"):
        cols[f"paper work {which}"] = [paper_work[c][0 if which == "steady" else 1]
                                       for c in cases]
    for truck, profile in cases:
        r = runs.get(f"{truck}_{profile}")
        s = r.summary if r is not None and r.ok else None
        lo = (s or {}).get("leading_outer_wheel") or {}
        lw = lead_wear(s) or {}
        for which in ("steady", "peak"):
            cols.setdefault(f"work {which}", []).append(lo.get(f"work_{which}_J_per_m"))
            for patch in PATCHES:
                pw = lw.get(patch) or {}
                rate = pw.get(f"wear_rate_{which}_kg_per_m_m2")
                cols.setdefault(f"{patch} wear {which}", []).append(
                    None if rate is None else rate / UG_PER_M_MM2)
                cols.setdefault(f"{patch} RCF {which}", []).append(
                    pw.get(f"rcf_damage_{which}"))
    order = ["paper work steady", "work steady", "paper work peak", "work peak",
             *(f"{p} {q} {w}" for q in ("wear", "RCF") for p in PATCHES
               for w in ("steady", "peak"))]
    fmt = {"work": lambda v: f"{v:.0f}", "wear": lambda v: f"{v:.3g}",
           "RCF": lambda v: f"{v:.2e}"}
    rk = {k: ranks(cols[k]) for k in order}
    rows = []
    for i, (truck, profile) in enumerate(cases):
        row = [f"{pt.TRUCK_LABEL[truck]}, {pt.PROFILE_LABEL[profile]}"]
        for k in order:
            v = cols[k][i]
            kind = "work" if "work" in k else ("wear" if "wear" in k else "RCF")
            row.append("—" if v is None else f"{fmt[kind](v)} ({rk[k][i]})")
        rows.append(row)
    unit = {"paper": " [ft*lb/ft]", "work": " [J/m]", "wear": " [ug/(m.mm2)]", "RCF": ""}
    header = ["case"] + [k + unit[k.split()[0] if k.split()[0] in unit else k.split()[1]]
                         for k in order]
    return header, rows


# ---------------------------------------------------------------------- figures
def _wear_histories(run_dir: Path, side: str) -> dict[str, np.ndarray] | None:
    import pyarrow.parquet as pq

    p = Path(run_dir) / "timeseries.parquet"
    if not p.is_file():
        return None
    names = {"t": "t_s"}
    for patch, k in (("tread", "1"), ("flange", "2")):
        names[f"rate_{patch}"] = f"wear.rate_{side}{k}[1]"
        names[f"rcf_{patch}"] = f"wear.rcf_{side}{k}[1]"
    try:
        present = set(pq.read_schema(p).names)
        if not set(names.values()) <= present:
            return None
        table = pq.read_table(p, columns=list(names.values()))
    except Exception:  # unreadable file: the report says the figure is missing
        return None
    return {k: np.asarray(table.column(c).to_numpy(), dtype=float) for k, c in names.items()}


def wear_panel(run_id: str, run_dir: Path, side: str, path: Path) -> Path | None:
    """Tread/flange wear rate and RCF damage of the leading outer wheel; None if absent."""
    h = _wear_histories(run_dir, side)
    if h is None:
        return None
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), dpi=100, sharex=True)
    for patch, color in (("tread", "C0"), ("flange", "C3")):
        axes[0].plot(h["t"], h[f"rate_{patch}"] / UG_PER_M_MM2, color=color, lw=1.0,
                     label=f"{patch} patch")
        axes[1].plot(h["t"], h[f"rcf_{patch}"] * 1e5, color=color, lw=1.0,
                     label=f"{patch} patch")
    for t in mode_change_times(run_dir):
        for ax in axes:
            ax.axvline(t, color="k", lw=0.7, ls=":", alpha=0.7)
    axes[0].set_ylabel("USFD wear rate\n[ug/(m.mm2)]")
    second_axis(axes[0], UG_PER_M_MM2, "[kg/(m.m2)]")
    axes[1].set_ylabel("WLRM RCF damage\nper axle [1e-5]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    wheel = "right" if side == "R" else "left"
    axes[0].set_title(f"{run_id}: leading outer ({wheel}) wheel, wear and RCF per patch\n"
                      "(dotted: wheelset 1 contact-mode changes)", fontsize=10)
    fig.tight_layout()
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))
    finally:
        plt.close(fig)


# ---------------------------------------------------------------------- section
def wear_blocks(out: Path, runs: Mapping[str, Any]) -> list[Any]:
    """The section's blocks (figures written under ``out/figures``)."""
    blocks: list[Any] = [Heading("Wear and rolling-contact fatigue indices")]
    any_summary = next((r.summary for r in runs.values() if lead_wear(r.summary)), None)
    cs = (any_summary or {}).get("wear") or {}
    blocks.append(Para(
        "Leading outer wheel, per contact patch (tread = main patch, flange = the second "
        "patch of two-point contact): USFD wear rate from T-gamma/A and WLRM RCF damage per "
        "axle passage from T-gamma (docs/model.md §2.6; coefficient set "
        f"`{cs.get('coefficient_set', '—')}`: {cs.get('material', '—')}). The paper "
        "publishes no wear or RCF numbers: only its contact-work ranking is compared. "
        "Rank in parentheses, 1 = lowest of the six cases. Paper work: Table 4 "
        "(steady and peak, ft*lb/ft); ours in J/m (1 ft*lb/ft = 4.448 J/m). Steady = mean "
        "over the last 0.5 s, peak = largest value of the run."))
    header, rows = ranking_table(runs)
    blocks.append(Table(header, rows))
    for truck in pt.TRUCKS:
        for profile in pt.PROFILES:
            rid = f"{truck}_{profile}"
            r = runs.get(rid)
            lw = lead_wear(r.summary) if r is not None else None
            if r is None or lw is None:
                continue
            fig = wear_panel(rid, r.path, lw["side"], out / "figures" / f"wear_{rid}.png")
            if fig is not None:
                blocks.append(Figure(fig.relative_to(out), f"{rid}: tread and flange wear "
                                                           "rate and RCF damage"))
    return blocks
