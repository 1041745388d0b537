"""Re-derive the calibrated defaults of the built-in profiles (docs/model.md §2.1).

Three numbers are adjusted, each to one published figure of the paper:

* new AAR ``flange_thickness``: flange clearance (two-point onset) 0.32 in on the
  worn rail, 56.5 in gauge, 53 3/8 in back-to-back;
* Heumann ``cone_length``: tape line over the rail point of the tape slope when
  the wheelset is centred (conformal treads need this alignment);
* Heumann ``tread_radius``: equivalent conicity 0.20 at 1 mm amplitude.

Run: ``.venv/bin/python benchmarks/calibrate_profiles.py`` (about 20 s). Prints
the values; the defaults in ``wheelrail/preprocessing/builtin_profiles.py`` are these, rounded.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from railcosim.fmus.common.units import IN
from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import (
    heumann_wheel,
    new_aar_wheel,
    worn_rail,
)
from railcosim.fmus.wheelrail.preprocessing.geometry import PairSetup, build_table, centred_pair
from railcosim.fmus.wheelrail.preprocessing.profiles import wheel_back_offset


def main() -> None:
    rail = worn_rail()

    def clearance_error(t_in: float) -> float:
        s = centred_pair(new_aar_wheel(flange_thickness=t_in * IN), rail)
        ons = build_table(s, y_max=0.016, step=2e-4).meta["onsets"]["left"]
        return ons["y_m"] / IN - 0.32

    t = brentq(clearance_error, 1.20, 1.45, xtol=1e-5)
    print(f"new AAR flange_thickness = {t:.5f} in")

    w0 = heumann_wheel()
    t0 = w0.params["tape_slope"]
    te = math.radians(w0.params["tread_end_slope_deg"])
    k = int(np.argmin(np.abs(rail.slope(rail.y) - t0)))
    u0 = float(rail.y[k])

    def cone_length(r_in: float) -> float:
        w = heumann_wheel(tread_radius=r_in * IN, cone_length=0.0)
        yr, _ = PairSetup(w, rail).rail_origin()
        return (yr + u0 - 53.375 * IN / 2 - wheel_back_offset(w)) / math.cos(te)

    def conicity_error(r_in: float) -> float:
        w = heumann_wheel(tread_radius=r_in * IN, cone_length=cone_length(r_in))
        tab = build_table(centred_pair(w, rail), y_max=0.003, step=1e-4, amplitudes=(0.001,))
        return tab.meta["equivalent_conicity"]["0.0010"] - 0.20

    r = brentq(conicity_error, 12.5, 15.0, xtol=1e-4)
    print(f"Heumann tread_radius = {r:.4f} in, cone_length = {cone_length(r) / IN:.5f} in")


if __name__ == "__main__":
    main()
