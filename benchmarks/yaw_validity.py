"""Where the zero-yaw contact tables stop being good enough (docs/model.md §2.2, C-8a).

The run-time tables hold the contact geometry of a wheelset without yaw. For the
flanging wheel of each built-in pair (and the benchmark's S1002/UIC60 when
reference profiles are present) this computes the flange contact of the yawed wheelset
(contact locus, ``preprocessing.yaw``) at the table's roll, for yaw angles of attack
0..40 mrad, and prints the change of the flange contact angle and lateral
position against the table, and the angle of attack at which the angle error
first exceeds 0.005 rad (both signs are computed; a body of revolution yawed by
-psi is the mirror image in x of one yawed by +psi, so they agree).

Run: ``.venv/bin/python benchmarks/yaw_validity.py`` (about 1 min).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import (
    heumann_wheel,
    new_aar_wheel,
    worn_rail,
)
from railcosim.fmus.wheelrail.preprocessing.geometry import PairSetup, build_table, centred_pair
from railcosim.fmus.wheelrail.preprocessing.profile_files import read_simpack
from railcosim.fmus.wheelrail.preprocessing.yaw import initial_contact, locus

LIMIT = 0.005  #: flange contact-angle error that ends the zero-yaw tables' validity [rad]
YAWS = np.arange(0.0, 0.0401, 0.002)
SHARED = Path(os.environ.get("RAILCOSIM_SHARED_DIR", Path(__file__).resolve().parents[1].parent
                             / "shared")) / "data" / "profiles"


def pairs() -> list[tuple[str, PairSetup, tuple[float, ...]]]:
    out = [("new AAR / worn rail", centred_pair(new_aar_wheel(), worn_rail()), (0.0, 0.5e-3)),
           ("Heumann / worn rail", centred_pair(heumann_wheel(), worn_rail()), (0.0, 1e-3))]
    if SHARED.is_dir():
        out.append(("S1002 / UIC60", PairSetup(
            read_simpack(SHARED / "MBench_S1002_v3.prw"),
            read_simpack(SHARED / "MBench_UIC60_v3.prr"), gauge=1.435, gauge_depth=0.014,
            back_to_back=1.360, r0=0.460, back_offset=0.070), (0.25e-3, 3.75e-3)))
    return out


def main() -> None:
    print("| pair | shift y [mm] | zero-yaw flange angle [rad] (locus at zero yaw - table: "
          "angle / position) | AoA where error > 0.005 rad "
          "(+psi / -psi) [mrad] | angle / position change at 10 mrad | at 24 mrad |")
    print("|---|---|---|---|---|---|")
    for name, setup, beyond in pairs():
        table = build_table(setup, y_max=0.016, step=2e-4)
        fc = table.meta["flange_clearance_m"]["left"]
        for extra in beyond:
            y = fc + extra + 1e-6
            k = int(np.argmin(np.abs(table.y - y)))
            y = float(table.y[k])
            d = table.data
            two = d["left_n_contacts"][k] == 2 and d["left_carrying"][k] == 2
            p = "left2" if (two or d["left2_contact_angle_rad"][k] > 0.7) else "left"
            if not np.isfinite(d[f"{p}_rail_contact_y_m"][k]):
                p = "left"
            u0, d0 = d[f"{p}_rail_contact_y_m"][k], d[f"{p}_contact_angle_rad"][k]
            s0, phi = d[f"{p}_wheel_contact_y_m"][k], d["roll_rad"][k]
            fine = dict(ds=2e-6, dy=2e-6, s_range=(s0 - 2e-3, s0 + 2e-3))
            rows = {}
            ref0 = initial_contact(locus(setup, 1, y, phi, 0.0, **fine), near_u=u0)
            rows["zero"] = (ref0.delta - d0, ref0.rail_y - u0)
            for sgn in (1, -1):
                for psi in YAWS:
                    ref = initial_contact(locus(setup, 1, y, phi, sgn * psi, **fine),
                                          near_u=u0)
                    rows[(sgn, round(psi * 1e3, 2))] = (ref.delta - d0, ref.rail_y - u0)
            lim = []
            for sgn in (1, -1):
                err = np.array([abs(rows[(sgn, round(psi * 1e3, 2))][0]) for psi in YAWS])
                j = int(np.argmax(err > LIMIT)) if np.any(err > LIMIT) else None
                if j is None:
                    lim.append(f"> {YAWS[-1] * 1e3:.0f}")
                else:  # linear between the scanned yaws
                    t = (LIMIT - err[j - 1]) / (err[j] - err[j - 1])
                    lim.append(f"{(YAWS[j - 1] + t * (YAWS[j] - YAWS[j - 1])) * 1e3:.1f}")
            z = rows["zero"]
            print(f"| {name} | {y * 1e3:.2f} | {d0:.4f} ({z[0]:+.0e} / {z[1] * 1e3:+.0e} mm) | "
                  f"{lim[0]} / {lim[1]} | "
                  f"{_worst(rows, 10.0)} | {_worst(rows, 24.0)} |")


def _worst(rows: dict, psi_mrad: float) -> str:
    a = max((rows[(sg, psi_mrad)] for sg in (1, -1)), key=lambda v: abs(v[0]))
    return f"{a[0]:+.4f} rad / {a[1] * 1e3:+.3f} mm"


if __name__ == "__main__":
    main()
