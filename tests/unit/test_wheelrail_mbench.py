"""The Manchester contact benchmark, case A-2.2, against CONTACT's published outputs.

S1002 on UIC60 1:40 (gauge 1435 mm at 14 mm, back-to-back 1360 mm, flange back
70 mm from the taping line, radius 460 mm), wheelset shifts 0..10 mm with yaw
2.4 mrad per mm and the benchmark's roll. Reference: CONTACT's example
``mbench_a22`` (E.A.H. Vollebregt, open-source CONTACT, github.com/eve70a/CONTACT,
``examples/mbench_a22_right.ref_out`` and ``mbench_a22_left.ref_out``, commit
d431cdb): per case its input (shift, roll, yaw) and its outputs "CONTACT
REFERENCE LOCATION" (XCP(TR), DELTCP(TR), YCP(R), YCP(W)) and APPROACH of the one
patch per wheel, copied below as published.

What is compared (docs/model.md §2.2, C-8a/C-8b): CONTACT reports a patch at its
weighted centre of the interpenetration region at the solved approach, not at
the initial contact point (at y = 0 they are 1.4 mm apart on S1002). The test
places the wheelset as the benchmark does, computes the contact locus of the
yawed wheelset from our profile reader and placement (``preprocessing.yaw``),
lowers it by CONTACT's published approach and weights as CONTACT does. Only the
approach is taken from CONTACT's results. Tolerances: lateral positions on rail
and wheel 0.05 mm, contact angle 2e-4 rad (DELTCP is published to 1e-4 rad),
longitudinal position 0.1 mm.

Frames: CONTACT's right wheel flanges at y > 0; ours is the left (side +1), with
``roll_ours = -roll``, ``yaw_ours = +yaw``; its right-rail/right-wheel lateral
coordinates are our profile coordinates (field side +), its left-side ones their
negatives; contact angle ``delta_ours = -DELTCP`` (right), ``+DELTCP`` (left).

The one exception, stated: case 11 (5.0 mm, 12 mrad) on the flanging wheel has
two interpenetration regions about 7 mm apart (the tread jump), which CONTACT
blends into one patch by a rule not reproduced here; the test checks that the
two regions exist there and leaves the position out.

``.venv/bin/python tests/unit/test_wheelrail_mbench.py`` prints the comparison table.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railcosim.fmus.wheelrail.preprocessing.geometry import PairSetup, build_table
from railcosim.fmus.wheelrail.preprocessing.profile_files import read_simpack
from railcosim.fmus.wheelrail.preprocessing.yaw import initial_contact, locus, weighted_reference

#: (case, y_ws [mm], ROLL [rad], YAW [rad], right wheel, left wheel); per wheel
#: (APPROACH [mm], XCP(TR) [mm], DELTCP(TR) [rad], YCP(R) [mm], YCP(W) [mm]), as published
PUBLISHED = [
    ( 1,  0.00, +0.0000e+00, 0.0000,
     (1.596e-02,  +0.0000, -0.0290,  -8.6600,  +1.8726),
     (1.596e-02,  +0.0000, +0.0290,  +8.6600,  -1.8726)),
    ( 2,  0.50, -2.3040e-05, 0.0012,
     (1.948e-02,  -0.8614, -0.0568, -16.0300,  -6.0075),
     (1.859e-02,  +0.8940, +0.0211,  +6.3233,  -4.7204)),
    ( 3,  1.00, -5.0490e-05, 0.0024,
     (2.448e-02,  -1.7013, -0.0696, -18.5418,  -9.0305),
     (1.946e-02,  +1.7955, +0.0176,  +5.2886,  -6.2694)),
    ( 4,  1.50, -8.1030e-05, 0.0036,
     (2.489e-02,  -2.5385, -0.0753, -19.1554, -10.1558),
     (2.007e-02,  +2.7017, +0.0152,  +4.5657,  -7.5089)),
    ( 5,  2.00, -1.1280e-04, 0.0048,
     (2.480e-02,  -3.3682, -0.0806, -19.6178, -11.1296),
     (2.054e-02,  +3.6112, +0.0134,  +4.0270,  -8.5660)),
    ( 6,  2.50, -1.4570e-04, 0.0060,
     (2.461e-02,  -4.1890, -0.0862, -20.0706, -12.0933),
     (2.094e-02,  +4.5233, +0.0121,  +3.6148,  -9.4982)),
    ( 7,  3.00, -1.8030e-04, 0.0072,
     (2.439e-02,  -4.9990, -0.0923, -20.5627, -13.0963),
     (2.128e-02,  +5.4373, +0.0110,  +3.2967, -10.3382)),
    ( 8,  3.50, -2.1680e-04, 0.0084,
     (2.410e-02,  -5.7956, -0.0994, -21.1254, -14.1700),
     (2.158e-02,  +6.3530, +0.0102,  +3.0525, -11.1063)),
    ( 9,  4.00, -2.5570e-04, 0.0096,
     (2.370e-02,  -6.5746, -0.1078, -21.7944, -15.3505),
     (2.185e-02,  +7.2699, +0.0096,  +2.8681, -11.8167)),
    (10,  4.50, -2.9770e-04, 0.0108,
     (2.310e-02,  -7.3279, -0.1185, -22.6421, -16.7104),
     (2.209e-02,  +8.1878, +0.0091,  +2.7335, -12.4799)),
    (11,  5.00, -3.5540e-04, 0.0120,
     (2.719e-02,  -6.9999, -0.2905, -33.4470, -28.0471),
     (2.232e-02,  +9.1066, +0.0088,  +2.6368, -13.1136)),
    (12,  5.50, -4.7770e-04, 0.0132,
     (2.926e-02,  -7.3700, -0.3363, -34.4157, -29.5701),
     (2.255e-02, +10.0266, +0.0085,  +2.5580, -13.7601)),
    (13,  6.00, -6.2720e-04, 0.0144,
     (2.728e-02,  -7.3822, -0.4176, -35.3954, -31.1222),
     (2.278e-02, +10.9471, +0.0084,  +2.5116, -14.3878)),
    (14,  6.50, -4.3760e-03, 0.0156,
     (3.623e-02,  +5.8010, -1.1591, -42.0394, -40.2622),
     (2.369e-02, +11.8913, +0.0064,  +1.9083, -17.2354)),
    (15,  7.00, -6.3930e-03, 0.0168,
     (3.563e-02,  +2.3584, -1.0634, -41.4881, -41.1389),
     (2.412e-02, +12.8140, +0.0064,  +1.9234, -18.6704)),
    (16,  7.50, -7.6420e-03, 0.0180,
     (3.524e-02,  +0.5078, -1.0006, -41.0693, -41.8043),
     (2.438e-02, +13.7311, +0.0070,  +2.0885, -19.6018)),
    (17,  8.00, -8.6060e-03, 0.0192,
     (3.494e-02,  -0.9036, -0.9501, -40.7010, -42.3894),
     (2.458e-02, +14.6457, +0.0077,  +2.3103, -20.3458)),
    (18,  8.50, -9.4080e-03, 0.0204,
     (3.469e-02,  -2.1179, -0.9065, -40.3617, -42.9279),
     (2.474e-02, +15.5584, +0.0086,  +2.5645, -20.9835)),
    (19,  9.00, -1.0100e-02, 0.0216,
     (3.447e-02,  -3.2265, -0.8676, -40.0422, -43.4346),
     (2.489e-02, +16.4697, +0.0095,  +2.8403, -21.5501)),
    (20,  9.50, -1.0710e-02, 0.0228,
     (3.428e-02,  -4.2731, -0.8321, -39.7376, -43.9174),
     (2.501e-02, +17.3797, +0.0105,  +3.1318, -22.0650)),
    (21, 10.00, -1.1260e-02, 0.0240,
     (3.411e-02,  -5.2821, -0.7992, -39.4446, -44.3815),
     (2.511e-02, +18.2884, +0.0115,  +3.4351, -22.5401)),
]
TOL_POS, TOL_ANGLE, TOL_X = 0.05e-3, 2.0e-4, 0.1e-3
#: (case, our side) left out of the position/angle comparison (module docstring)
BLENDED = {(11, 1)}


def mbench_setup(profiles: Path) -> PairSetup:
    """The benchmark's wheelset on its track (flange back 70 mm from the taping line)."""
    return PairSetup(read_simpack(profiles / "MBench_S1002_v3.prw"),
                     read_simpack(profiles / "MBench_UIC60_v3.prr"), gauge=1.435,
                     gauge_depth=0.014, back_to_back=1.360, r0=0.460, back_offset=0.070)


def compare(setup: PairSetup) -> list[dict]:
    """Ours minus CONTACT per case and wheel (SI); our side +1 is CONTACT's right wheel."""
    out = []
    for case, y_mm, roll, yaw, right, left in PUBLISHED:
        y, phi = y_mm * 1e-3, -roll
        for side, (pen, xcp, dcp, ycp_r, ycp_w) in ((1, right), (-1, left)):
            lc = locus(setup, side, y, phi, yaw)
            ref = weighted_reference(setup, lc, y, phi, yaw, pen * 1e-3)
            out.append(dict(case=case, y=y, yaw=yaw, side=side, locus=lc, ref=ref,
                            d_rail=ref.rail_y - side * ycp_r * 1e-3,
                            d_wheel=ref.wheel_y - side * ycp_w * 1e-3,
                            d_delta=ref.delta + side * dcp, d_x=ref.x_track - xcp * 1e-3,
                            contact_rail=side * ycp_r * 1e-3, contact_delta=-side * dcp))
    return out


@pytest.fixture(scope="module")
def results(shared_dir):
    return compare(mbench_setup(shared_dir / "data/profiles"))


def test_reference_points_agree_with_contact(results):
    checked = [r for r in results if (r["case"], r["side"]) not in BLENDED]
    assert len(checked) == 2 * len(PUBLISHED) - len(BLENDED)
    for r in checked:
        where = f"case {r['case']} side {r['side']}"
        assert abs(r["d_rail"]) <= TOL_POS, where
        assert abs(r["d_wheel"]) <= TOL_POS, where
        assert abs(r["d_delta"]) <= TOL_ANGLE, where
        assert abs(r["d_x"]) <= TOL_X, where


def test_the_blended_case_has_two_interpenetration_regions(results):
    for r in results:
        if (r["case"], r["side"]) in BLENDED:
            lc, pen = r["locus"], r["ref"].approach
            inside = (lc.gap < lc.gap.min() + pen).astype(int)
            assert np.count_nonzero(np.diff(inside) == 1) + inside[0] == 2


def test_zero_yaw_locus_reproduces_the_table(shared_dir):
    """Two independent solvers of ours: the table's rigid contact vs the locus minimum."""
    setup = mbench_setup(shared_dir / "data/profiles")
    table = build_table(setup, y_max=0.010, step=5e-4)
    d = table.data
    for y in (0.0, 0.003, 0.0055, 0.008):
        k = int(np.argmin(np.abs(table.y - y)))
        for side, name in ((1, "left"), (-1, "right")):
            ini = initial_contact(locus(setup, side, y, d["roll_rad"][k], 0.0))
            assert ini.rail_y == pytest.approx(d[f"{name}_rail_contact_y_m"][k], abs=2e-5)
            assert ini.wheel_y == pytest.approx(d[f"{name}_wheel_contact_y_m"][k], abs=2e-5)
            # the angle agrees as far as the position does, at the rail's curvature there
            tol = 1e-4 + 2e-5 * abs(d[f"{name}_rail_curv_1pm"][k])
            assert ini.delta == pytest.approx(d[f"{name}_contact_angle_rad"][k], abs=tol)


def main() -> None:
    import sys

    profiles = Path(sys.argv[1]) if len(sys.argv) > 1 else (
        Path(__file__).resolve().parents[2].parent / "shared/data/profiles")
    res = compare(mbench_setup(profiles))
    print("| case | y [mm] | yaw [mrad] | wheel | CONTACT rail y (our coord.) [mm] "
          "| ours - CONTACT: rail y [mm] | wheel y [mm] | angle [mrad] | x [mm] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in res:
        flag = " (blended, not compared)" if (r["case"], r["side"]) in BLENDED else ""
        print(f"| {r['case']} | {r['y'] * 1e3:.1f} | {r['yaw'] * 1e3:.1f} | "
              f"{'flanging' if r['side'] == 1 else 'other'}{flag} | "
              f"{r['contact_rail'] * 1e3:+.4f} | {r['d_rail'] * 1e3:+.4f} | "
              f"{r['d_wheel'] * 1e3:+.4f} | {r['d_delta'] * 1e3:+.3f} | {r['d_x'] * 1e3:+.4f} |")
    ok = [r for r in res if (r["case"], r["side"]) not in BLENDED]
    print(f"max |ours - CONTACT| over {len(ok)} wheel-cases: rail "
          f"{max(abs(r['d_rail']) for r in ok) * 1e3:.4f} mm, wheel "
          f"{max(abs(r['d_wheel']) for r in ok) * 1e3:.4f} mm, angle "
          f"{max(abs(r['d_delta']) for r in ok):.2e} rad, x "
          f"{max(abs(r['d_x']) for r in ok) * 1e3:.4f} mm")


if __name__ == "__main__":
    main()
