"""Sweep definitions: keys, values, ids and table rows (no Dask)."""

from __future__ import annotations

from pathlib import Path

import pytest

from railcosim.orchestrator.errors import SweepError
from railcosim.orchestrator.study.sweep import flatten
from railcosim.orchestrator.study.sweep_grid import (
    build_grid,
    parse_vary,
    resolve_key,
    run_id,
)

BASE = Path(__file__).resolve().parents[2] / "scenarios" / "paper" / "spiral_25ft.toml"


def test_keys_dotted_bare_alias_and_fmu_parameters():
    assert resolve_key("track.spiral") == ("track.spiral", None)
    assert resolve_key("spiral") == ("track.spiral", None)
    assert resolve_key("spiral_length") == ("track.spiral", None)
    assert resolve_key("fmu.vehicle.parameters.k_py") == ("fmu.vehicle.parameters.k_py", None)
    key, err = resolve_key("vehicle.sped")
    assert key is None and "did you mean 'vehicle.speed'" in err


def test_parse_vary_collects_every_problem():
    with pytest.raises(SweepError) as e:
        parse_vary(["track.spirl=1ft", "speed=", "friction=0.2,,0.3", "friction=0.2,0.2",
                    "spiral=25ft", "track.spiral=50ft", "noequals"])
    msg = str(e.value)
    assert msg.startswith("6 problem(s)")
    for part in ("did you mean 'track.spiral'", "empty range", "empty value",
                 "repeated value(s) 0.2", "already varied", "expected key=v1,v2"):
        assert part in msg
    with pytest.raises(SweepError, match="at least one --vary"):
        parse_vary([])


def test_grid_is_the_product_with_deterministic_ids(tmp_path):
    tasks = build_grid(BASE, ["spiral_length=25ft,50ft", "contact.friction=0.2,0.3"], tmp_path,
                       sets={"run.t_end": "auto"})
    assert len(tasks) == 4
    assert tasks[0].params == (("track.spiral", "25ft"), ("contact.friction", "0.2"))
    assert ("run.t_end", "auto") in tasks[0].overrides
    again = build_grid(BASE, ["spiral_length=25ft,50ft", "contact.friction=0.2,0.3"], tmp_path,
                       sets={"run.t_end": "auto"})
    assert [t.run_id for t in tasks] == [t.run_id for t in again]
    assert len({t.run_id for t in tasks}) == 4
    assert tasks[0].run_id.startswith("spiral=25ft_friction=0.2-")
    assert Path(tasks[0].out_dir) == tmp_path / "runs" / tasks[0].run_id
    assert run_id({"a.b": "1"}) != run_id({"a.b": "1.0"})


def test_values_are_checked_by_the_scenario_schema(tmp_path):
    with pytest.raises(SweepError) as e:
        build_grid(BASE, ["track.spiral=-5ft,10 lbf", "vehicle.truck=conventionl"], tmp_path)
    msg = str(e.value)
    assert "nothing was run" in msg
    assert "--vary track.spiral=-5ft" in msg and "out of range" in msg
    assert "--vary track.spiral=10 lbf" in msg and "dimension" in msg
    assert "did you mean 'conventional'" in msg


def test_flatten_keeps_scalars_and_wheelsets():
    flat = flatten({"a": 1, "b": {"c": None, "d": [1, 2]},
                    "wheelsets": [{"x": 1.0}, {"x": 2.0}]})
    assert flat == {"a": 1, "b.c": None, "b.d.count": 2, "wheelsets.1.x": 1.0,
                    "wheelsets.2.x": 2.0}


def test_a_range_in_vary_says_ranges_are_not_values():
    from railcosim.orchestrator.errors import SweepError
    from railcosim.orchestrator.study.sweep_grid import parse_vary

    with pytest.raises(SweepError) as err:
        parse_vary(["track.spiral=50ft..150ft"])
    assert ("--vary 'track.spiral=50ft..150ft': '50ft..150ft' is not a value (a sweep takes "
            "a list, not a range)") in str(err.value)
