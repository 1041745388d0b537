"""Figures of docs/model.md §2 (wheel/rail contact). Run from the repository root:

    .venv/bin/python docs/make_wheelrail_figures.py

Writes docs/figures/wheelrail_*.png: the built-in profiles, the geometry tables of
the two paper pairs (new AAR / worn rail, Heumann / worn rail) and, where the
benchmark's profile files are available, the S1002 / UIC60 pair.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from railcosim.fmus.common.units import IN  # noqa: E402
from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import (  # noqa: E402
    heumann_wheel,
    new_aar_wheel,
    worn_rail,
)
from railcosim.fmus.wheelrail.preprocessing.geometry import (  # noqa: E402
    PairSetup,
    build_table,
    centred_pair,
)
from railcosim.fmus.wheelrail.preprocessing.plots import plot_table  # noqa: E402
from railcosim.fmus.wheelrail.preprocessing.profile_files import read_simpack  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "figures"
SHARED = Path(os.environ.get("RAILCOSIM_SHARED_DIR", ROOT.parent / "shared")) / "data" / "profiles"


def profiles_figure() -> Path:
    rail = worn_rail()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6), dpi=90)
    for a, zoom in zip(ax, (False, True), strict=True):
        for wheel, col in ((new_aar_wheel(), "b"), (heumann_wheel(), "g")):
            s = centred_pair(wheel, rail)
            yr, ztop = s.rail_origin()
            a.plot((s.wheel_origin + wheel.y) / IN, -wheel.z / IN, col, lw=1.2,
                   label=f"{wheel.name} wheel (centred)")
        a.plot((yr + rail.y) / IN, (rail.z - ztop) / IN, "k", lw=1.2, label="worn rail, 1:40")
        a.set_aspect("equal")
        a.set_xlabel("lateral position from track centre [in]")
        a.set_ylabel("height [in]")
        if zoom:
            a.set_xlim(27.4, 29.6)
            a.set_ylim(-1.2, 0.3)
            a.set_title("throat and flange (left wheel)", fontsize=9)
        else:
            a.set_ylim(-1.6, 0.6)
            a.legend(fontsize=7, loc="lower left")
            a.set_title("built-in profiles, 56.5 in gauge, 53 3/8 in back-to-back", fontsize=9)
    fig.tight_layout()
    path = OUT / "wheelrail_profiles.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    print(profiles_figure())
    for name, wheel in (("new_aar", new_aar_wheel()), ("heumann", heumann_wheel())):
        setup = centred_pair(wheel, worn_rail())
        table = build_table(setup, y_max=0.016, step=1e-4)
        print(plot_table(table, setup, OUT / f"wheelrail_table_{name}.png"))
    if SHARED.is_dir():
        setup = PairSetup(read_simpack(SHARED / "MBench_S1002_v3.prw"),
                          read_simpack(SHARED / "MBench_UIC60_v3.prr"), gauge=1.435,
                          gauge_depth=0.014, back_to_back=1.360, r0=0.460, back_offset=0.070)
        table = build_table(setup, y_max=0.010, step=1e-4)
        print(plot_table(table, setup, OUT / "wheelrail_table_s1002_uic60.png",
                         shifts_mm=tuple(np.arange(-6.0, 10.0, 2.0))))


if __name__ == "__main__":
    main()
