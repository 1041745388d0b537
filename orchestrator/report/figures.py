"""Figures of the reproduction report that combine runs (matplotlib, Agg backend).

``comparison_<profile>.png``: the three truck designs on one profile (leading
outer wheel lateral force [lb], wheelset 1 angle of attack [mrad], leading
outer wheel contact work [ft*lb/ft]) from each run's ``timeseries.parquet``,
contact-mode changes of wheelset 1 marked. ``spiral_study.png``: peak (and
steady) flanging-wheel lateral force against spiral length. The report sits
beside the paper's tables, so its figures use the paper's units on the main
axis and SI (kN, J/m, m) on a second one (the rule of
:mod:`~railcosim.orchestrator.report.plots`). The per-run time
histories are the PNGs :mod:`~railcosim.orchestrator.report.plots` writes with each run.
"""

from __future__ import annotations

import json
from collections.abc import Collection, Mapping, Sequence
from pathlib import Path

import numpy as np

from railcosim.fmus.common.units import FT

from .columns import lateral_force_column, outer_side, work_columns
from .files import atomic_write
from .paper_targets import LBF_N, PROFILE_LABEL, TRUCK_LABEL, TRUCKS
from .plots import second_axis


def _plt():
    import matplotlib  # deferred: matplotlib (only when plotting)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # deferred: matplotlib (Agg chosen first)

    return plt


def _save(fig, path: Path) -> Path:
    plt = _plt()
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png"))
    finally:
        plt.close(fig)


def load_histories(run_dir: Path, hand: str = "left") -> dict[str, np.ndarray] | None:
    """t [s], lateral force [lb], aoa [mrad], work [ft*lb/ft] of one run, or None."""
    import pyarrow.parquet as pq  # deferred: pyarrow (only when a run's histories are read)

    p = Path(run_dir) / "timeseries.parquet"
    if not p.is_file():
        return None
    try:
        schema_names = pq.read_schema(p).names
        side = outer_side(hand)
        lat, sign = lateral_force_column(dict.fromkeys(schema_names), side)
        work = work_columns(dict.fromkeys(schema_names), side, 1)
        wanted = [c for c in ("t_s", lat, "vehicle.psi_ws[1]", *(work or [])) if c]
        wanted = [c for c in wanted if c in schema_names]
        table = pq.read_table(p, columns=wanted)
    except Exception:  # unreadable file: the report says the figure is missing
        return None
    cols = {c: np.asarray(table.column(c).to_numpy(), dtype=float) for c in wanted}
    if "t_s" not in cols:
        return None
    out = {"t": cols["t_s"]}
    if lat in cols:
        out["force_lb"] = sign * cols[lat] / LBF_N
    if "vehicle.psi_ws[1]" in cols:
        out["aoa_mrad"] = cols["vehicle.psi_ws[1]"] * 1e3
    if work and all(w in cols for w in work):
        out["work"] = np.sum([cols[w] for w in work], axis=0) / LBF_N
    return out


def already_drawn(path: Path, drawn: Collection[Path]) -> bool:
    """``path`` is one of the figures ``drawn`` for this report (on the batch's cluster,
    :mod:`~railcosim.orchestrator.study.side_jobs`) and is there."""
    return Path(path).is_file() and Path(path).resolve() in {Path(d).resolve() for d in drawn}


def comparison_path(out: Path, profile: str) -> Path:
    return Path(out) / "figures" / f"comparison_{profile}.png"


def comparison_runs(out: Path, profile: str, run_ids: Collection[str]) -> dict[str, Path]:
    """Truck -> run folder of the runs on ``profile`` among ``run_ids`` (as the report's
    :func:`~.scoring.collect_runs` names them)."""
    return {t: Path(out) / "runs" / f"{t}_{profile}" for t in TRUCKS
            if f"{t}_{profile}" in run_ids}


def draw_comparison_panel(out: Path, profile: str) -> Path | None:
    """:func:`comparison_panel` of ``profile`` from the run folders in ``out``, as the
    report draws it (a job on the batch's cluster once its runs are done)."""
    base = Path(out) / "runs"
    ids = {d.name for d in base.iterdir() if d.is_dir()} if base.is_dir() else set()
    return comparison_panel(profile, comparison_runs(out, profile, ids),
                            comparison_path(out, profile))


def mode_change_times(run_dir: Path) -> list[float]:
    try:
        ev = json.loads((Path(run_dir) / "events.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    return [float(m["t_s"]) for m in ev.get("mode_changes", []) if m.get("wheelset") == 1]


def comparison_panel(profile: str, runs: Mapping[str, Path], path: Path,
                     hands: Mapping[str, str] | None = None) -> Path | None:
    """The trucks on ``profile`` (``runs``: truck -> run folder); None if nothing to plot."""
    data = {truck: load_histories(d, (hands or {}).get(truck, "left"))
            for truck, d in runs.items()}
    data = {k: v for k, v in data.items() if v is not None}
    if not data:
        return None
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), dpi=100, sharex=True)
    for i, (truck, h) in enumerate(data.items()):
        color = f"C{i}"
        for ax, key in zip(axes, ("force_lb", "aoa_mrad", "work"), strict=True):
            if key in h:
                ax.plot(h["t"], h[key], color=color, lw=1.0, label=TRUCK_LABEL.get(truck, truck))
        for t in mode_change_times(runs[truck]):
            for ax in axes:
                ax.axvline(t, color=color, lw=0.8, ls=":", alpha=0.8)
    axes[0].set_ylabel("lead outer wheel\nlateral force [lb]")
    axes[1].set_ylabel("wheelset 1\nangle of attack [mrad]")
    axes[2].set_ylabel("lead outer wheel\ncontact work [ft*lb/ft]")
    second_axis(axes[0], LBF_N / 1e3, "[kN]")
    second_axis(axes[2], LBF_N, "[J/m]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title(f"{PROFILE_LABEL.get(profile, profile)} profile: truck designs compared\n"
                      "(dotted: wheelset 1 contact-mode changes)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def spiral_plot(points: Sequence[tuple[float, float | None, float | None]],
                path: Path) -> Path | None:
    """``points``: (spiral length [ft], peak [lb], steady [lb]); None if no values."""
    pts = sorted(p for p in points if p[1] is not None or p[2] is not None)
    if not pts:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=100)
    xs = [p[0] for p in pts if p[1] is not None]
    ax.plot(xs, [p[1] for p in pts if p[1] is not None], "o-", label="peak")
    xs2 = [p[0] for p in pts if p[2] is not None]
    ax.plot(xs2, [p[2] for p in pts if p[2] is not None], "s--", label="steady")
    ax.set_xlabel("spiral length [ft]")
    ax.set_ylabel("flanging-wheel lateral force [lb]")
    second_axis(ax, LBF_N / 1e3, "[kN]")
    top = ax.secondary_xaxis("top", functions=(lambda v: v * FT, lambda v: v / FT))
    top.set_xlabel("spiral length [m]")
    ax.set_title("Spiral-length study: conventional truck, new AAR, 10 deg, 45 ft/s")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return _save(fig, path)
