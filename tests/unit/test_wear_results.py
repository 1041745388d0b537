"""Per-patch wear columns and the summary's wear block (orchestrator/report/wear_results.py).

Synthetic WheelRail columns with T-gamma and area chosen so every value is known by
hand from the published forms (docs/model.md §2.6): a tread patch at 40 N on 80 mm^2
(0.5 N/mm^2, mild: 2.65 ug/(m.mm^2); RCF on the rising branch), a flange patch at
2000 N on 50 mm^2 (40 N/mm^2, severe plateau; RCF zero, wear-dominated).
"""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.orchestrator.cosim.statistics import Statistics
from railcosim.orchestrator.report.results import (
    Result,
    summarize,
    validate_summary,
    with_wear_columns,
)
from railcosim.orchestrator.report.wear import BUILTIN
from railcosim.orchestrator.report.wear_results import wear_columns
from railcosim.orchestrator.study.scenario import scenario_from_dict

MM2 = 1e-6
N = 2001


def run(hand: str = "left") -> Result:
    sc = scenario_from_dict({
        "track": {"degrees": "10 deg", "hand": hand},
        "vehicle": {"speed": "45 ft/s", "truck": "conventional"},
        "contact": {"profile": "new_aar"}, "run": {"t_end": "2 s"}})
    t = np.linspace(0.0, 2.0, N)
    cols = {"t_s": t}
    for i in range(1, 5):
        for s in "LR":
            cols[f"wheelrail.F_rail_{s}[{i}]"] = np.zeros(N)
            # tread: T-gamma 40 N on 80 mm^2 (0.5 N/mm^2, mild; RCF rising)
            cols[f"wheelrail.W_{s}1[{i}]"] = np.full(N, 40.0)
            cols[f"wheelrail.A_{s}1[{i}]"] = np.full(N, 80.0 * MM2)
            # flange: no contact until t = 1 s, then 2000 N on 50 mm^2 (40 N/mm^2, severe)
            on = t >= 1.0
            cols[f"wheelrail.W_{s}2[{i}]"] = np.where(on, 2000.0, 0.0)
            cols[f"wheelrail.A_{s}2[{i}]"] = np.where(on, 50.0 * MM2, 0.0)
    return Result(sc, cols, Statistics(accepted=N - 1, t_reached_s=2.0, wall_time_s=1.0))


def test_columns_from_t_gamma_and_area():
    cols = wear_columns(run().columns, BUILTIN["usfd_r8t"])
    assert len(cols) == 3 * 2 * 2 * 4  # rate, mass loss, rcf x patches x sides x wheelsets
    rate, unit, desc = cols["wear.rate_R1[1]"]
    assert unit == "kg/(m.m2)" and "right tread" in desc
    np.testing.assert_allclose(rate, 5.3 * 0.5 * 1e-3, rtol=1e-12)  # 2.65 ug/(m.mm^2)
    np.testing.assert_allclose(cols["wear.mass_loss_R1[1]"][0], 2.65 * 80 * 1e-9, rtol=1e-12)
    np.testing.assert_allclose(cols["wear.rcf_R1[1]"][0], 5e-5 * 25 / 50, rtol=1e-12)
    flange = cols["wear.rate_L2[3]"][0]
    t = run().columns["t_s"]
    assert np.all(flange[t < 1.0] == 0.0)  # no contact: no wear, no RCF
    np.testing.assert_allclose(flange[t >= 1.0], 55.0e-3, rtol=1e-12)
    assert np.all(cols["wear.rcf_L2[3]"][0] == 0.0)  # 2000 N: wear-dominated, no RCF


@pytest.mark.parametrize("hand, outer", [("left", "R"), ("right", "L")])
def test_summary_block_steady_and_peak(hand, outer):
    s = summarize(run(hand))
    assert validate_summary(s) == []
    w = s["wear"]
    assert w["coefficient_set"] == "usfd_r8t" and len(w["wheels"]) == 8
    lead = w["leading_outer_wheel"]
    assert (lead["wheelset"], lead["side"]) == (1, outer)
    tread, flange = lead["tread"], lead["flange"]
    assert tread["t_gamma_steady_N"] == pytest.approx(40.0)
    assert tread["wear_rate_steady_kg_per_m_m2"] == pytest.approx(2.65e-3)
    assert tread["rcf_damage_peak"] == pytest.approx(2.5e-5)
    assert flange["wear_rate_steady_kg_per_m_m2"] == pytest.approx(55e-3)
    assert flange["mass_loss_peak_kg_per_m"] == pytest.approx(55 * 50 * 1e-9)
    assert flange["rcf_damage_peak"] == 0.0
    assert s["timeseries_units"]["wear.rcf_L2[4]"] == "1"


def test_parquet_gets_the_wear_columns_with_units():
    columns, info = with_wear_columns(run())
    assert "wear.rate_L1[1]" in columns and info["wear.mass_loss_R2[4]"][0] == "kg/m"


def test_no_area_columns_no_wear_block():
    r = run()
    r.columns = {k: v for k, v in r.columns.items() if ".A_" not in k}
    s = summarize(r)
    assert s["wear"] is None and validate_summary(s) == []
