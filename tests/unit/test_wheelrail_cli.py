"""``railcosim contact-table``: writes the table with the issue's columns and a plot."""

from __future__ import annotations

from typer.testing import CliRunner

from railcosim.fmus.wheelrail.wheelrail_table import ContactTable
from railcosim.orchestrator.cli import app


def test_contact_table_builtin_pair(tmp_path):
    out = tmp_path / "t.csv"
    res = CliRunner().invoke(app, ["contact-table", "--wheel", "new_aar", "--rail", "worn_rail",
                                   "--y-max-mm", "9", "--step-mm", "0.2", "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "two-point contact at the flange" in res.output
    assert (tmp_path / "t.png").stat().st_size > 10_000
    t = ContactTable.read_csv(out)
    for col in ("y_m", "roll_rad", "left_n_contacts", "right_n_contacts",
                "left_contact_angle_rad", "left_rolling_radius_m", "left_rail_contact_y_m",
                "right_contact_angle_rad", "right_rolling_radius_m", "right_rail_contact_y_m",
                "left2_contact_angle_rad", "right2_rolling_radius_m"):
        assert col in t.data
    assert t.y[0] < -0.0089 and t.y[-1] > 0.0089


def test_contact_table_bad_profile_is_a_clear_error(tmp_path):
    bad = tmp_path / "w.txt"
    bad.write_text("0 0\n1 1\nnot numbers\n")
    res = CliRunner().invoke(app, ["contact-table", "--wheel", str(bad), "--rail", "worn_rail",
                                   "-o", str(tmp_path / "t.csv")])
    assert res.exit_code == 2
    assert "w.txt, line 3: expected two numbers" in res.output


def test_contact_table_file_wheel_needs_its_flange_back(tmp_path):
    import json

    import pandas as pd

    from railcosim.fmus.wheelrail.preprocessing.profiles import new_aar_wheel, write_xy

    write_xy(new_aar_wheel(), tmp_path / "w.txt")
    args = ["contact-table", "--wheel", str(tmp_path / "w.txt"), "--rail", "worn_rail",
            "--y-max-mm", "4", "--step-mm", "0.2", "-o", str(tmp_path / "t.csv")]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2
    assert "flange-back position is not known" in res.output and "--flange-back-mm" in res.output
    assert not (tmp_path / "t.csv").exists()
    res = CliRunner().invoke(app, args + ["--flange-back-mm", "72.1"])
    assert res.exit_code == 0, res.output
    assert "flange back 72.100 mm from the wheel profile origin (given)" in res.output
    assert len(pd.read_csv(tmp_path / "t.csv")) > 40
    meta = json.loads((tmp_path / "t.json").read_text())
    assert meta["flange_back_offset_m"] == 0.0721 and meta["flange_back_source"] == "given"


def test_contact_table_output_ending_in_json_is_refused(tmp_path):
    res = CliRunner().invoke(app, ["contact-table", "--wheel", "new_aar", "--rail", "worn_rail",
                                   "--y-max-mm", "3", "--step-mm", "0.2",
                                   "-o", str(tmp_path / "t.json")])
    assert res.exit_code == 2
    assert "may not end in .json" in res.output
