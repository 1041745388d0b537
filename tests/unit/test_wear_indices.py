"""The wear and RCF functions (orchestrator/report/wear.py) against their published forms.

Expected values are computed here by hand from the published piecewise forms
(docs/model.md §2.6, W-1..W-4), not from the module: USFD R8T (Braghin et al. 2006,
from Lewis & Dwyer-Joyce 2004): 5.3 x below 10.4 N/mm^2, 55.0 up to 77.2 N/mm^2,
61.9 x - 4778.7 beyond [ug/(m.mm^2)]; WLRM (Burstow 2004): 0 below 15 N, linear
to 5e-5 at 65 N, linear to 0 at 175 N, 0 beyond.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railcosim.orchestrator.report.wear import (
    BUILTIN,
    CoefficientError,
    load_coefficients,
    mass_loss,
    rcf_damage,
    usfd_published,
    usfd_regime,
    wear_rate,
)

R8T = BUILTIN["usfd_r8t"]
MM2 = 1.0e-6  # m^2


@pytest.mark.parametrize("x, expected", [
    (0.0, 0.0),
    (5.0, 5.3 * 5.0),            # mild, between boundaries
    (10.39, 5.3 * 10.39),        # mild, just below the first boundary
    (10.4, 55.0),                # severe from the boundary on (published: 10.4 <= x)
    (40.0, 55.0),                # severe plateau
    (77.2, 55.0),                # severe up to and including 77.2
    (78.0, 55.0),                # the printed line (61.9*78 - 4778.7 = 49.5) is below the plateau
    (100.0, 61.9 * 100.0 - 4778.7),  # catastrophic line: 1411.3
    (200.0, 61.9 * 200.0 - 4778.7),
])
def test_usfd_at_and_between_the_regime_boundaries(x, expected):
    assert usfd_published(x, R8T.wear) == pytest.approx(expected, rel=1e-12, abs=1e-12)


def test_usfd_continuity_and_monotony():
    c = R8T.wear
    eps = 1e-9
    # the published step at 10.4: 5.3*10.4 = 55.12 -> 55.0 (kept, 0.2 %)
    assert usfd_published(10.4 - eps, c) == pytest.approx(55.12, abs=1e-6)
    assert usfd_published(10.4, c) == 55.0
    # at 77.2 the rate stays on the plateau, then joins the line where it crosses 55
    cross = (55.0 + 4778.7) / 61.9
    for x in (77.2 - eps, 77.2 + eps, cross - eps, cross + eps):
        assert usfd_published(x, c) == pytest.approx(55.0, abs=1e-6)
    x = np.linspace(10.4, 300.0, 20001)
    assert np.all(np.diff(usfd_published(x, c)) >= 0.0)
    assert list(usfd_regime([5.0, 10.4, 77.2, 77.3], c)) == [0, 1, 1, 2]


def test_si_wear_rate_and_mass_loss():
    # 400 N over 80 mm^2: 5 N/mm^2, mild: 26.5 ug/(m.mm^2) = 26.5e-3 kg/(m.m^2)
    assert wear_rate(400.0, 80.0 * MM2, R8T.wear) == pytest.approx(26.5e-3, rel=1e-12)
    # mass loss per metre = rate x area = 26.5 ug/(m.mm^2) * 80 mm^2 = 2120 ug/m
    assert mass_loss(400.0, 80.0 * MM2, R8T.wear) == pytest.approx(2120e-9, rel=1e-12)
    # severe: 2000 N over 50 mm^2 = 40 N/mm^2 -> 55 ug/(m.mm^2) * 50 mm^2 = 2750 ug/m
    assert mass_loss(2000.0, 50.0 * MM2, R8T.wear) == pytest.approx(2750e-9, rel=1e-12)


def test_zero_t_gamma_and_no_contact_give_zero():
    assert wear_rate(0.0, 80.0 * MM2, R8T.wear) == 0.0
    assert rcf_damage(0.0, R8T.rcf) == 0.0
    # an unloaded patch: no area, no T-gamma; no 0/0
    with np.errstate(all="raise"):
        assert wear_rate(np.zeros(3), np.zeros(3), R8T.wear).tolist() == [0.0] * 3
        assert mass_loss(np.zeros(3), np.zeros(3), R8T.wear).tolist() == [0.0] * 3
    # negative rounding residue of T-gamma counts as none
    assert wear_rate(-1e-12, 80.0 * MM2, R8T.wear) == 0.0


@pytest.mark.parametrize("tg, expected", [
    (0.0, 0.0), (15.0, 0.0),                     # below and at the onset
    (40.0, 5e-5 * 25.0 / 50.0),                  # rising: 2.5e-5
    (65.0, 5e-5),                                # the peak
    (120.0, 5e-5 * 55.0 / 110.0),                # falling: 2.5e-5
    (175.0, 0.0), (400.0, 0.0),                  # wear-dominated: cracks worn away
])
def test_wlrm_rcf_damage(tg, expected):
    assert rcf_damage(tg, R8T.rcf) == pytest.approx(expected, rel=1e-12, abs=1e-20)


def test_wlrm_is_continuous_at_its_breakpoints():
    for b in (15.0, 65.0, 175.0):
        lo, hi = rcf_damage(b - 1e-9, R8T.rcf), rcf_damage(b + 1e-9, R8T.rcf)
        assert abs(hi - lo) < 1e-14


GOOD = """name = "mine"
material = "test steel"
source = "hand"
[wear]
k_mild = 5.3
mild_severe = 10.4
severe = 55.0
severe_catastrophic = 77.2
k_catastrophic = 61.9
c_catastrophic = 4778.7
[rcf]
onset = 15.0
peak_at = 65.0
zero_at = 175.0
peak = 5e-5
"""


def test_a_coefficient_file_is_read(tmp_path: Path):
    (tmp_path / "set.toml").write_text(GOOD)
    cs = load_coefficients("set.toml", tmp_path)
    assert cs.name == "mine" and cs.wear == R8T.wear and cs.rcf == R8T.rcf


@pytest.mark.parametrize("edit, match", [
    (("mild_severe = 10.4", "mild_severe = 90.0"),
     r"wear\.severe_catastrophic = 77.2 must exceed wear\.mild_severe = 90"),
    (("peak_at = 65.0", "peak_at = 200.0"), r"rcf\.zero_at = 175 must exceed rcf\.peak_at"),
    (("k_mild = 5.3", "k_mild = -5.3"), r"wear\.k_mild = -5.3: negative; allowed >= 0"),
    (("peak = 5e-5", "peak = \"high\""), r"rcf\.peak = 'high': expected a finite number"),
    (("onset = 15.0\n", ""), r"rcf\.onset is required"),
    (("k_mild", "k_mlid"), r"wear\.k_mlid: unknown key"),
])
def test_bad_coefficient_files_name_file_and_key(tmp_path: Path, edit, match):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*edit))
    with pytest.raises(CoefficientError, match=match) as err:
        load_coefficients(str(path))
    assert str(path) in str(err.value)


def test_unknown_set_name_lists_the_valid_ones():
    with pytest.raises(CoefficientError, match=r"unknown coefficient set 'usfd_r9t'; "
                       r"allowed: usfd_r8t"):
        load_coefficients("usfd_r9t")
