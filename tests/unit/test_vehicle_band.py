"""Stiff parts of the vehicle integration (model.md V-19, V-22).

* the yaw friction damper's viscous band (time constant I_Tz/c_o = 0.13 ms): RK4
  sub-steps below the stability limit converge as the sub-step falls; above it the
  band chatters (so the FMU refuses such sub-steps);
* the spin-creep mode (time constant I_wy V/(2 f11 r0^2) ~ 0.2 ms): held creep torque
  over a 0.5 ms communication step diverges, the rate-corrected input (V-19) does not.
"""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.analysis import vehicle_standalone as A
from railcosim.fmus.vehicle.band import band_step_limit
from railcosim.fmus.vehicle.eom import STATE_NAMES, VehicleDivergenceError
from railcosim.fmus.vehicle.parameter_set import load_design

V, R = 13.716, 175.26
TRACK = A.RampSpiral(phi_c=A.balance_cant(V, R), radius=R)
REC = tuple(STATE_NAMES.index(n) for n in ("psi_T[1]", "dpsi_T[1]", "psi_ws[1]", "y_ws[1]"))


def test_band_limit_is_2_785_time_constants():
    p = load_design("conventional", "new_aar")
    tau = p.I_Tz / p.c_o
    assert tau == pytest.approx(1251 * 14.593903 * 0.3048**2 / (1e7 * 4.4482216 * 0.3048),
                                rel=1e-6)
    assert band_step_limit(p) == pytest.approx(2.785 * tau)
    assert 3.0e-4 < band_step_limit(p) < 4.0e-4  # below the paper's 0.5-0.75 ms steps


def test_spiral_entry_converges_as_the_sub_step_falls():
    p = load_design("conventional", "new_aar")
    runs = [A.run(p, V, 1.0, h_sub=hs, track=TRACK, record=REC)[1]
            for hs in (2.5e-4, 1.25e-4, 6.25e-5)]
    d1 = np.max(np.abs(runs[0] - runs[1]), axis=0)
    d2 = np.max(np.abs(runs[1] - runs[2]), axis=0)
    assert np.all(d2 < d1 / 2.5), (d1, d2)  # at least first order, ~2 with the kink
    # the friction damper slides in the spiral: truck 1 yaw rate relative to the
    # carbody exceeds the band (T_o/c_o) by far
    assert np.max(np.abs(runs[2][:, 1])) > 5 * p.T_o / p.c_o
    # and the finest pair differs by < 0.2% of the truck yaw-rate signal
    assert d2[1] < 2e-3 * np.max(np.abs(runs[2][:, 1]))


def test_sub_step_beyond_the_band_limit_chatters():
    p = load_design("conventional", "new_aar")
    fine = A.run(p, V, 1.0, h_sub=6.25e-5, track=TRACK, record=REC)[1]
    coarse = A.run(p, V, 1.0, h_sub=5.0e-4, track=TRACK, record=REC)[1]
    err = np.max(np.abs(coarse[:, 1] - fine[:, 1]))
    assert err > 0.05 * np.max(np.abs(fine[:, 1]))


class _HeldContact(A.LinearContact):
    def forces(self, x, kappa_w, p, V):
        Fy, Mz, Ts, J = super().forces(x, kappa_w, p, V)
        return Fy, Mz, Ts, tuple(0.0 * j for j in J)


def test_spin_creep_needs_the_rate_corrected_input():
    p = load_design("conventional", "new_aar")
    T = 420 * 4.4482216152605 * 0.3048
    f11 = 1.0e7  # Kalker f11 of a ~53 kN wheel load on 0.36 m wheels (model.md §3.9)
    with pytest.raises(VehicleDivergenceError, match=r"omega_ws\[\d\]"):
        A.run(p, V, 0.5, h=5e-4, track=TRACK, contact=_HeldContact(f11=f11, f22=f11),
              T_drive=T)
    t, om = A.run(p, V, 0.5, h=5e-4, track=TRACK, contact=A.LinearContact(f11=f11, f22=f11),
                  T_drive=T, record=(30, 31, 32, 33))
    # steady spin deviation: creep torque 2 f11 r0^2 dOmega / V balances the drive torque
    np.testing.assert_allclose(om[-1] - V / p.r_o, T * V / (2 * f11 * p.r_o**2), rtol=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("profile", ["new_aar", "heumann"])
def test_forced_steering_in_a_steady_curve_with_linear_creep(profile):
    """Spiral entry into a 575 ft curve at balance speed, linear-creep stand-in, 12 s:
    the linkage command settles within 4 % of the radial 2b/R (its lateral term adds
    2(G+1)dbar/b), and the friction damper carries no steady torque."""
    p = load_design("forced_steered", profile)
    rec = tuple(range(34))
    t, out = A.run(p, V, 12.0, track=TRACK, record=rec)
    x = out[-1]
    from railcosim.fmus.vehicle.eom import VehicleInputs, element_forces, station_positions

    k, dk, ph, dph = TRACK.at(station_positions(p, V * t[-1]))
    assert np.all(k == 1.0 / R)  # the whole car is in the body of the curve
    f = element_forces(x, VehicleInputs(V=V, kappa=k, dkappa_ds=dk, phi_se=ph,
                                        dphi_se_ds=dph), p)
    np.testing.assert_allclose(f["gamma"], 2 * p.b / R, rtol=4e-2)
    assert np.all(np.abs(f["M_fz"]) < 0.02 * p.T_o)
    assert np.all(np.abs(out[-1, 15:30]) < 1e-3)  # settled (carbody sway decays slowest)
