"""Result files: units in the Parquet file read back by pyarrow and pandas; file modes
follow the umask."""

from __future__ import annotations

import json
import os
import stat

import pandas as pd
import pyarrow.parquet as pq
import pytest
from fmpy import read_model_description
from typer.testing import CliRunner

from railcosim.orchestrator.cli import app

runner = CliRunner()


def run(scenario, out, *extra: str):
    res = runner.invoke(app, ["run", str(scenario), "--out", str(out), "-q", *extra],
                        catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return res


def test_every_column_has_the_fmus_unit_and_description(fake_scenario_file, fake_fmus,
                                                         tmp_path):
    out = tmp_path / "out"
    run(fake_scenario_file(t_end=0.05), out, "--no-plots")
    path = out / "timeseries.parquet"
    schema = pq.read_schema(path)
    declared = {}  # independent of the recorder: straight from the FMU files
    for role, fmu in fake_fmus.items():
        for v in read_model_description(str(fmu)).modelVariables:
            declared[f"{role}.{v.name}"] = (v.unit or "1", v.description or "")
    declared["t_s"] = ("s", None)
    declared["h_s"] = ("s", None)
    for name in schema.names:
        md = schema.field(name).metadata
        unit, description = md[b"unit"].decode(), md[b"description"].decode()
        want_unit, want_desc = declared[name]
        assert unit == want_unit, name
        if want_desc is not None:
            assert description == want_desc, name
        assert description, name
    assert schema.field("wheelrail.F_rail_R[1]").metadata[b"unit"] == b"N"
    assert schema.field("vehicle.y_ws[1]").metadata[b"unit"] == b"m"
    attrs = pd.read_parquet(path).attrs
    assert attrs["units"] == {n: declared[n][0] for n in schema.names}
    assert attrs["descriptions"]["t_s"] == "simulated time of the sample"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timeseries_units"] == attrs["units"]
    assert summary["t_reached_s"] == pytest.approx(0.05)
    assert summary["steady_window_s"] == 0.5


@pytest.mark.parametrize("mask", [0o022, 0o027])
def test_result_files_take_the_mode_the_umask_allows(fake_scenario_file, tmp_path, mask):
    out = tmp_path / "out"
    old = os.umask(mask)
    try:
        run(fake_scenario_file(t_end=0.05), out)
    finally:
        os.umask(old)
    files = sorted(p for p in out.iterdir() if p.is_file())
    assert {p.name for p in files} >= {"timeseries.parquet", "summary.json", "events.json",
                                       "lateral.png"}
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask, p.name
