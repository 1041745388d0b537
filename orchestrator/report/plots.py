"""PNG plots of a run (matplotlib, Agg backend), contact-mode changes marked.

``lateral.png`` wheelset lateral excursions, ``aoa.png`` angles of attack,
``lateral_force.png`` the leading outer wheel's lateral force, ``work.png``
contact work of the leading outer wheel, the front truck and the vehicle.
Units, one rule for every figure of railcosim: SI on the main axis, with
convenient prefixes (mm, mrad, kN, J/m); the paper's units (in, deg, lb,
ft*lb/ft; mph for the stability plots of study/stability_run.py) on a second
axis for the quantities the paper reports, so a value can be read
beside the paper's without converting. The reproduction report, whose tables
hold the paper's numbers, uses the paper's units on the main axis and SI on the
second (:mod:`~railcosim.orchestrator.report.figures`). Each file is written
atomically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from railcosim.fmus.common.stations import N_WHEELSETS
from railcosim.fmus.common.units import IN as IN_M
from railcosim.fmus.common.units import LBF as LBF_N

from .columns import lateral_force_column, outer_side, work_columns
from .files import atomic_write

_MODE_NAMES = {0: "single-point", 1: "two-point left", 2: "two-point right"}


def second_axis(ax: Any, factor: float, label: str) -> Any:
    """A right-hand axis showing the left one's values times ``factor``, labelled."""
    sec = ax.secondary_yaxis("right", functions=(lambda v: v * factor, lambda v: v / factor))
    sec.set_ylabel(label)
    return sec


def _figure():
    import matplotlib  # deferred: matplotlib (only when plotting)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # deferred: matplotlib (Agg chosen first)

    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    return plt, fig, ax


def _mark_modes(ax: Any, result: Any) -> None:
    colors = ["C0", "C1", "C2", "C3"]
    seen = set()
    for mc in result.stats.mode_changes:
        label = None
        key = mc.wheelset
        if key not in seen:
            label = f"mode change, wheelset {mc.wheelset}"
            seen.add(key)
        ax.axvline(mc.t_s, color=colors[(mc.wheelset - 1) % 4], lw=0.6, ls=":", label=label)


def _save(plt: Any, fig: Any, path: Path) -> Path:
    def w(tmp: Path) -> None:
        fig.savefig(tmp, format="png")
    try:
        return atomic_write(path, w)
    finally:
        plt.close(fig)


def _title(result: Any, what: str) -> str:
    sc = result.scenario
    tail = "" if result.complete else " (INCOMPLETE)"
    return f"{sc.name}: {what}{tail}"


def plot_all(result: Any, out_dir: Path) -> list[Path]:
    """Write the four plots into ``out_dir``; returns their paths."""
    cols = result.columns
    t = np.asarray(cols["t_s"])
    out = Path(out_dir)
    paths = []

    for fname, row, scale, unit, what, second in (
        ("lateral.png", "y_ws", 1e3, "mm", "wheelset lateral excursion",
         (1e-3 / IN_M, "y_ws [in]")),
        ("aoa.png", "psi_ws", 1e3, "mrad", "wheelset angle of attack",
         (1e-3 * 180.0 / np.pi, "psi_ws [deg]")),
    ):
        plt, fig, ax = _figure()
        for i in range(1, N_WHEELSETS + 1):
            c = cols.get(f"vehicle.{row}[{i}]")
            if c is not None:
                ax.plot(t, np.asarray(c) * scale, lw=1.0, label=f"wheelset {i}")
        _mark_modes(ax, result)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{row} [{unit}]")
        if second is not None:
            second_axis(ax, *second)
        ax.set_title(_title(result, what))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        paths.append(_save(plt, fig, out / fname))

    side = outer_side(result.scenario.track.hand)
    name, sign = lateral_force_column(cols, side)
    plt, fig, ax = _figure()
    c = cols.get(name) if name else None
    if c is not None:
        ax.plot(t, sign * np.asarray(c) / 1e3, lw=1.0,
                label=f"wheelset 1, {'right' if side == 'R' else 'left'} (outer) wheel")
    _mark_modes(ax, result)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"lateral force, {name.split('.')[-1] if name else '-'} [kN]")
    second_axis(ax, 1e3 / LBF_N, "lateral force [lb]")
    ax.set_title(_title(result, "leading outer wheel lateral force"))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    paths.append(_save(plt, fig, out / "lateral_force.png"))

    plt, fig, ax = _figure()

    def wheel(s: str, ws: int) -> np.ndarray | None:
        names = work_columns(cols, s, ws)
        return None if names is None else np.sum([np.asarray(cols[n]) for n in names], axis=0)

    lead = wheel(side, 1)
    parts = {ws: [wheel(s, ws) for s in ("L", "R")] for ws in range(1, N_WHEELSETS + 1)}
    if lead is not None:
        ax.plot(t, lead, lw=1.0, label="leading outer wheel")
    if all(p is not None for ws in (1, 2) for p in parts[ws]):
        ax.plot(t, np.sum([p for ws in (1, 2) for p in parts[ws]], axis=0), lw=1.0,
                label="front truck")
    if all(p is not None for ps in parts.values() for p in ps):
        ax.plot(t, np.sum([p for ps in parts.values() for p in ps], axis=0), lw=1.0,
                label="vehicle")
    _mark_modes(ax, result)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("contact work [J/m]")
    second_axis(ax, 1.0 / LBF_N, "contact work [ft*lb/ft]")
    ax.set_title(_title(result, "contact work"))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    paths.append(_save(plt, fig, out / "work.png"))
    return paths
