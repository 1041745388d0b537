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

from collections.abc import Collection, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import paper_targets as pt
from .blocks import Figure, Heading, Para, Table
from .figures import already_drawn, mode_change_times
from .files import atomic_write
from .plots import second_axis
from .run_folder import read_summary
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


#: the table's value columns: (label, unit, summary key of a patch or None, scale, format)
_PATCH_COLUMNS = (
    ("wear", "ug/(m.mm2)", "wear_rate_{w}_kg_per_m_m2", 1.0 / UG_PER_M_MM2, "{:.3g}"),
    ("mass loss", "ug/m", "mass_loss_{w}_kg_per_m", 1.0e9, "{:.0f}"),
    ("RCF", "1", "rcf_damage_{w}", 1.0, "{:.2e}"),
)


def _columns(runs: Mapping[str, Any]) -> list[tuple[str, list[float | None], str]]:
    """(header, value per case, format) of every column, in table order."""
    cases = _cases()
    summaries = []
    for truck, profile in cases:
        r = runs.get(f"{truck}_{profile}")
        summaries.append(r.summary if r is not None and r.ok else None)
    out = []
    for w in ("steady", "peak"):
        k = 0 if w == "steady" else 1
        out.append((f"paper work {w} [ft*lb/ft]", [pt.judged_values(pt.paper_row(
            t, p, "flanging_wheel_work"))[k] for t, p in cases], "{:.0f}"))
        out.append((f"work {w} [J/m]", [((s or {}).get("leading_outer_wheel") or {}).get(
            f"work_{w}_J_per_m") for s in summaries], "{:.0f}"))
    for label, unit, key, scale, fmt in _PATCH_COLUMNS:
        for patch in PATCHES:
            for w in ("steady", "peak"):
                vals = []
                for s in summaries:
                    v = ((lead_wear(s) or {}).get(patch) or {}).get(key.format(w=w))
                    vals.append(None if v is None else v * scale)
                shown = "" if unit == "1" else f" [{unit}]"
                out.append((f"{patch} {label} {w}{shown}", vals, fmt))
    return out


def ranking_table(runs: Mapping[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the six-case ranking table (leading outer wheel); ranks are
    taken on the values as shown, so values equal to the shown digits tie."""
    cols = _columns(runs)
    rows = [[f"{pt.TRUCK_LABEL[t]}, {pt.PROFILE_LABEL[p]}"] for t, p in _cases()]
    for _, vals, fmt in cols:
        shown = [None if v is None else fmt.format(v) for v in vals]
        rk = ranks([None if x is None else float(x) for x in shown])
        for row, x, r in zip(rows, shown, rk, strict=True):
            row.append("—" if x is None else f"{x} ({r})")
    return ["case"] + [h for h, _, _ in cols], rows


# ---------------------------------------------------------------------- figures
def _wear_histories(run_dir: Path, side: str) -> dict[str, np.ndarray] | None:
    import pyarrow.parquet as pq  # deferred: pyarrow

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
    import matplotlib  # deferred: matplotlib (Agg backend chosen before pyplot loads)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # deferred: matplotlib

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
def wear_panel_path(out: Path, run_id: str) -> Path:
    return Path(out) / "figures" / f"wear_{run_id}.png"


def draw_wear_panel(out: Path, run_id: str) -> Path | None:
    """:func:`wear_panel` of run ``run_id`` of the study in ``out``, as the report draws it
    (a job on the batch's cluster, right after the run: :mod:`..study.side_jobs`)."""
    run_dir = Path(out) / "runs" / run_id
    lw = lead_wear(read_summary(run_dir))
    if lw is None:
        return None
    return wear_panel(run_id, run_dir, lw["side"], wear_panel_path(out, run_id))


def wear_blocks(out: Path, runs: Mapping[str, Any],
                drawn: Collection[Path] = ()) -> list[Any]:
    """The section's blocks (figures written under ``out/figures``; those in ``drawn``
    were drawn for this report already, by :func:`draw_wear_panel`)."""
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
            path = wear_panel_path(out, rid)
            fig = path if already_drawn(path, drawn) else wear_panel(rid, r.path,
                                                                     lw["side"], path)
            if fig is not None:
                blocks.append(Figure(fig.relative_to(out), f"{rid}: tread and flange wear "
                                                           "rate and RCF damage"))
    return blocks
