"""``railcosim contact-table``: writes the table with the issue's columns and a plot."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from railcosim.fmus.wheelrail.geometry_table import ContactTable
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

    from railcosim.fmus.wheelrail.preprocessing.builtin_profiles import new_aar_wheel
    from railcosim.fmus.wheelrail.preprocessing.profile_files import write_xy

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


def _readme_own_profile_command() -> list[str]:
    """The README's own-profile `contact-table` example, as written there."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    line = next(ln for ln in readme.splitlines() if "contact-table --wheel MY_WHEEL.prw" in ln)
    return line.split("#")[0].split()[1:]  # without .venv/bin/railcosim and the comment


def test_the_readme_own_profile_example_runs_with_the_reference_profiles(shared_dir, tmp_path):
    """Issue 25 item 8: with S1002/UIC60 (gauge face 14.57 mm deep) the README's example
    failed on the 0.625 in default gauge depth."""
    prof = shared_dir / "data" / "profiles"
    args = [{"MY_WHEEL.prw": str(prof / "MBench_S1002_v3.prw"),
             "MY_RAIL.prr": str(prof / "MBench_UIC60_v3.prr"),
             "t.csv": str(tmp_path / "t.csv")}.get(a, a) for a in _readme_own_profile_command()]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "tread conicity" in res.output and "--y-max-mm 16" in res.output


def test_a_gauge_face_too_short_suggests_the_gauge_depth(shared_dir, tmp_path):
    prof = shared_dir / "data" / "profiles"
    res = CliRunner().invoke(app, ["contact-table", "--wheel", str(prof / "MBench_S1002_v3.prw"),
                                   "--rail", str(prof / "MBench_UIC60_v3.prr"),
                                   "--flange-back-mm", "70", "-o", str(tmp_path / "t.csv")])
    assert res.exit_code == 2
    assert res.stderr.startswith("railcosim contact-table: rail 'MBench_UIC60_v3': gauge face "
                                 "does not reach 0.01588 m below the top (it reaches 0.01457 m)")
    assert "give --gauge-depth-mm at most 14.57 (--gauge-depth-mm 14 for standard-gauge" in \
        res.stderr


def test_tread_conicity_does_not_depend_on_the_table_extent(shared_dir):
    """C-24 fits |y| <= 2 mm: the rows at +/-2 mm are in it for any y_max (they fell out
    with linspace rounding at 16 mm: 0.2580 there against 0.2541 at 10 mm)."""
    from railcosim.fmus.wheelrail.preprocessing.geometry import (
        PairSetup,
        build_table,
        tread_conicity,
    )
    from railcosim.fmus.wheelrail.preprocessing.profile_files import load_profile

    prof = shared_dir / "data" / "profiles"  # model.md §2.2's S1002 / UIC60 command
    setup = PairSetup(load_profile(str(prof / "MBench_S1002_v3.prw"), "wheel"),
                      load_profile(str(prof / "MBench_UIC60_v3.prr"), "rail"),
                      r0=0.46, gauge=1.435, gauge_depth=0.014, back_to_back=1.36,
                      back_offset=0.070)
    tables = [build_table(setup, y_max=y, step=1e-4) for y in (0.016, 0.010)]
    windows = [t.y[np.abs(t.y) <= 0.002 + 1e-9] for t in tables]
    assert len(windows[0]) == len(windows[1]) and windows[0][-1] == pytest.approx(0.002)
    assert tables[0].meta["tread_conicity"] == pytest.approx(tables[1].meta["tread_conicity"],
                                                             rel=1e-9)
    assert tables[0].meta["tread_conicity"] == tread_conicity(tables[0])
