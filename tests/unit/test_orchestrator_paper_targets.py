"""The encoded Tables 3/4 against targets_tables_3_4.csv; conversions; misprint readings."""

from __future__ import annotations

import pytest

from railcosim.orchestrator.report import paper_targets as pt


def test_encoded_table_matches_the_csv(shared_dir):
    path = shared_dir / "spec" / "targets_tables_3_4.csv"
    if not path.is_file():
        pytest.skip(f"{path} not present")
    assert pt.cross_check_csv(path) == ("identical", [])
    rows = pt.read_csv(path)
    assert len(rows) == 12 and 2 * len(rows) == 24  # the 24 published numbers
    notes = {r.key for r in rows if r.note}
    assert notes == set(pt.MISPRINT_READINGS)  # the CSV flags exactly our two misprints


def test_relative_csv_path_points_beside_the_repository():
    p = pt.csv_path()
    assert p.parts[-3:] == ("shared", "spec", "targets_tables_3_4.csv")


def test_cross_check_reports_differences(tmp_path):
    p = tmp_path / "t.csv"
    lines = ["truck,profile,quantity,steady,peak,percent_increase,unit,note"]
    for r in pt.PAPER_TABLE:
        steady = 4521 if r.key == ("conventional", "new_aar", pt.QUANTITIES[0]) else r.steady
        lines.append(f"{r.truck},{r.profile},{r.quantity},{steady},{r.peak},"
                     f"{r.percent_increase},{r.unit},")
    p.write_text("\n".join(lines) + "\n")
    status, problems = pt.cross_check_csv(p)
    assert status == "differs"
    assert problems == ["conventional/new_aar/flanging_wheel_lateral_force.steady: code 4520, "
                        "CSV 4521.0"]
    assert pt.cross_check_csv(tmp_path / "absent.csv") == ("absent", [])


def test_conversions_and_percentages():
    assert pt.n_to_lb(4448.2216152605) == pytest.approx(1000.0, rel=1e-15)
    assert pt.work_si_to_paper(444.82216152605) == pytest.approx(100.0, rel=1e-15)
    assert pt.percent_difference(110.0, 100.0) == pytest.approx(10.0)
    assert pt.percent_increase(4520, 5270) == pytest.approx(16.5929, abs=1e-4)
    assert pt.within_tolerance(120.0, 100.0) is True
    assert pt.within_tolerance(120.01, 100.0) is False
    assert pt.within_tolerance(None, 100.0) is None


def test_misprint_readings_are_self_consistent():
    for key, readings in pt.MISPRINT_READINGS.items():
        row = pt.paper_row(*key)
        assert sum(r.chosen for r in readings) == 1
        for r in readings:
            assert 100 * (r.peak / r.steady - 1) == pytest.approx(row.percent_increase)
    heu = pt.paper_row("conventional", "heumann", pt.QUANTITIES[0])
    assert pt.judged_values(heu) == pytest.approx((4057.377, 4950.0), abs=1e-3)
    aar = pt.paper_row("forced_steered", "new_aar", pt.QUANTITIES[0])
    assert pt.judged_values(aar) == pytest.approx((3475.806, 4310.0), abs=1e-3)
    plain = pt.paper_row("self_steered", "heumann", pt.QUANTITIES[0])
    assert pt.judged_values(plain) == (3940.0, 4800.0)
