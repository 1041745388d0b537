"""Fixtures of the orchestrator tests: fake Vehicle/WheelRail FMUs + the real Track.fmu."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "fakes"))

from fake_fmus import build_fakes  # noqa: E402

#: The fake system's known switching instants (fake_slaves.py defaults):
#: wheelset i reaches y_fc = 0.008128 m at (i-1)*0.05 + 0.008128/0.1 s.
Y_FC, Y_RATE, DELAY = 0.008128, 0.1, 0.05
SWITCH_TIMES = tuple(i * DELAY + Y_FC / Y_RATE for i in range(4))


@pytest.fixture(scope="session")
def fake_builds(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """identifier -> path of every fake FMU (fake_slaves.py), built once."""
    return build_fakes(tmp_path_factory.mktemp("fake_fmus"))


@pytest.fixture(scope="session")
def fake_fmus(fake_builds, fmu_path) -> dict[str, Path]:
    """role -> FMU path: FakeVehicle, FakeWheelRail and the project's Track."""
    return {"vehicle": fake_builds["FakeVehicle"], "wheelrail": fake_builds["FakeWheelRail"],
            "track": fmu_path("Track")}


SCENARIO = """
[scenario]
name = "fake"
[track]
degrees = "10 deg"
tangent = "50 m"
[vehicle]
speed = "45 ft/s"
truck = "conventional"
[contact]
profile = "new_aar"
[run]
t_end = "{t_end} s"
[output]
decimation = {decimation}
[step]
policy = "paper"
switch_tolerance = "1e-5 s"
[fmu.vehicle]
path = "{vehicle}"
{parameter_set}
[fmu.wheelrail]
path = "{wheelrail}"
[fmu.track]
path = "{track}"
"""


@pytest.fixture
def fake_scenario_file(tmp_path: Path, fake_fmus):
    """``fake_scenario_file(t_end=0.3, decimation=1, fail_time=None)`` -> a TOML path."""

    def make(t_end: float = 0.3, decimation: int = 1, fail_time: float | None = None,
             name: str = "fake.toml") -> Path:
        vp = "" if fail_time is None else f"parameters = {{ fail_time = \"{fail_time} s\" }}"
        text = SCENARIO.format(t_end=t_end, decimation=decimation, parameter_set=vp,
                               **{k: str(v) for k, v in fake_fmus.items()})
        path = tmp_path / name
        path.write_text(text)
        return path

    return make


@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster as the sweep makes it: 2 processes, 1 thread each, 1 retry on death."""
    import logging

    import dask
    from distributed import LocalCluster

    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        c = LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                         dashboard_address=":0", silence_logs=logging.ERROR)
    yield c
    c.close()
