"""Plots of a profile pair and its contact-geometry table (preprocessing; matplotlib)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...common.units import IN
from ..geometry_table import ContactTable
from .geometry import PairSetup, carrying, rolling_radius_difference


def plot_table(table: ContactTable, setup: PairSetup, path: str | Path,
               shifts_mm: tuple[float, ...] = ()) -> Path:
    """Four panels: left wheel/rail with contact points, contact angles, dr, roll (PNG)."""
    import matplotlib  # deferred: matplotlib (only when plotting)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: matplotlib (Agg chosen first)

    path = Path(path)
    d = table.data
    y = table.y * 1e3
    yr, ztop = setup.rail_origin()
    fig, ax = plt.subplots(2, 2, figsize=(10, 7.2), dpi=90)
    a = ax[0, 0]
    wy, wz = setup.wheel.resampled(2e-4)
    ry, rz = setup.rail.resampled(2e-4)
    a.plot((yr + ry) * 1e3, (rz - ztop) * 1e3, "k-", lw=1.2, label="rail (left)")
    a.plot((setup.wheel_origin + wy) * 1e3, -wz * 1e3, "b-", lw=1.2,
           label="wheel (left, centred)")
    if not shifts_mm:
        hi = table.y[-1] * 1e3
        shifts_mm = tuple(np.round(np.linspace(-0.75 * hi, 0.95 * hi, 9), 2))
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(shifts_mm)))
    for s, col in zip(shifts_mm, colours, strict=True):
        k = int(np.argmin(np.abs(y - s)))
        label = f"y = {y[k]:.1f} mm"
        for p, mk in (("left", "o"), ("left2", "s")):
            u = d[f"{p}_rail_contact_y_m"][k]
            if np.isfinite(u):
                z = float(setup.rail.z_at(u)) - ztop
                a.plot((yr + u) * 1e3, z * 1e3, mk, ms=4, color=col, label=label)
                label = None  # one legend entry per shift (points of one shift share it)
    a.set_xlabel("lateral position from track centre [mm]")
    a.set_ylabel("height [mm]")
    a.set_aspect("equal")
    a.set_ylim(-45, 35)
    a.legend(fontsize=6, loc="upper left", ncol=3)
    a.set_title("profiles; contact points on the rail (colour: wheelset shift y)", fontsize=8)
    a = ax[0, 1]
    a.plot(y, np.degrees(carrying(table, "left", "contact_angle_rad")), label="left")
    a.plot(y, np.degrees(carrying(table, "right", "contact_angle_rad")), label="right")
    two = d["left_n_contacts"] == 2
    if np.any(two):
        a.plot(y[two], np.degrees(d["left2_contact_angle_rad"][two]), "rs", ms=5,
               label="jumps: both points touch")
        a.plot(y[two], np.degrees(d["left_contact_angle_rad"][two]), "rs", ms=5)
    a.set_xlabel("wheelset shift y [mm]")
    a.set_ylabel("contact angle [deg]")
    a.legend(fontsize=7)
    a = ax[1, 0]
    dr = rolling_radius_difference(table) * 1e3
    a.plot(y, dr, label="r_L - r_R")
    lam = table.meta.get("tread_conicity")
    if lam:
        a.plot(y, 2 * lam * y, "k--", lw=0.8, label=f"2*{lam:.3f}*y (tread conicity)")
    a.set_xlabel("wheelset shift y [mm]")
    a.set_ylabel("rolling radius difference [mm]")
    a.legend(fontsize=7)
    a = ax[1, 1]
    a.plot(y, carrying(table, "left", "wheel_contact_y_m") * 1e3, label="left, on wheel")
    a.plot(y, carrying(table, "left", "rail_contact_y_m") * 1e3, label="left, on rail")
    a.set_xlabel("wheelset shift y [mm]")
    a.set_ylabel("contact position in profile coordinates [mm]")
    b = a.twinx()
    b.plot(y, d["roll_rad"] * 1e3, "k:", lw=1.0, label="wheelset roll (right axis)")
    b.set_ylabel("wheelset roll [mrad]")
    lines = a.get_legend_handles_labels()
    more = b.get_legend_handles_labels()
    a.legend(lines[0] + more[0], lines[1] + more[1], fontsize=7)
    m = table.meta
    eq = m.get("equivalent_conicity", {})
    eqs = ", ".join(f"{float(k) * 1e3:.0f} mm: {v:.3f}" for k, v in list(eq.items())[:4])
    fc = m.get("flange_clearance_m", {}).get("left")
    fig.suptitle(f"{m.get('wheel')} / {m.get('rail')}: tread conicity {lam:.4f}; equivalent "
                 f"conicity {eqs};\nflange clearance "
                 + (f"{fc * 1e3:.2f} mm ({fc / IN:.3f} in)" if fc else "-")
                 + ("; two-point" if m.get("onsets", {}).get("left") else "; single-point")
                 + (f"; flange back {m['flange_back_offset_m'] * 1e3:.2f} mm from the wheel "
                    "profile origin" if "flange_back_offset_m" in m else ""),
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
