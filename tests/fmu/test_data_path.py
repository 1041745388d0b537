"""The runtime's data path (fmus/runtime/railcosim_fmi2.c, docs/interfaces.md "The
runtime's data path") against its Python path, in fmpy (our master's host library).

``RAILCOSIM_FMU_DATA_PATH=python`` makes an instance use the Python path for every
get, set and state call (the way the runtime worked before the memory path, and the
way pythonfmu's binary works); each test runs both and requires the same:

- every refusal (an output set, a non-finite value, a parameter after
  initialisation, an unknown value reference, a wrong variable type) gives the
  same status and the same logged message, naming the variable;
- the values read, and a whole co-simulation, are bit-identical;
- a serialised memory state restores into another instance of the FMU (and a state
  of the Python path into a memory-path instance), and re-stepping is bit-identical;
  a state of another FMU is refused with a message.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
import c_host  # noqa: E402
from logged_fmu import LoggedFmu  # noqa: E402

PATHS = ("memory", "python")
H = 1.0e-3
STATIONS = [40.0, 38.0, 25.0, 23.0, 39.0, 24.0, 31.5]


def _raw(fmu: Path, unpack: Path, path: str, name: str = "inst") -> LoggedFmu:
    """An instance of ``fmu`` on data path ``path`` (skips for pythonfmu's binary)."""
    inst = LoggedFmu(fmu, unpack, name)
    if not c_host.carries_railcosim_runtime(inst.folder, inst.identifier):
        pytest.skip(f"{fmu.name} carries pythonfmu's binary (no C compiler at build)")
    return inst.instantiate(path)


@pytest.fixture
def track(fmu_path, tmp_path):
    made: list[LoggedFmu] = []

    def make(path: str, name: str = "track") -> LoggedFmu:
        inst = _raw(fmu_path("Track"), tmp_path / f"u{len(made)}", path, name).initialised()
        made.append(inst)
        return inst

    yield make
    for inst in made:
        inst.fmu.freeInstance()


#: each refusal: (description, call on an instance, the message part that names the cause)
CASES = {
    "output set": (lambda r: r.fmu.setReal([r.vr["kappa[1]"]], [0.1]),
                   "track: variable kappa[1] is an output; it cannot be set"),
    "non-finite value": (lambda r: r.fmu.setReal([r.vr["s_station[1]"], r.vr["s_station[2]"]],
                                                 [30.0, math.nan]),
                         "track: variable s_station[2] = nan is not finite; allowed: a finite "
                         "value in m"),
    "parameter after initialisation": (
        lambda r: r.fmu.setReal([r.vr["s_station[1]"], r.vr["k_rail"]], [30.0, 1.0e8]),
        "track: variable k_rail is a parameter (variability fixed); it can be set only "
        "before fmi2ExitInitializationMode, not in step mode"),
    "unknown value reference (set)": (lambda r: r.fmu.setReal([r.vr["s_station[1]"], 100000],
                                                              [30.0, 1.0]),
                                      "track: value reference out of range in [",),
    "unknown value reference (get)": (lambda r: r.fmu.getReal([100000]),
                                      "track: value reference out of range in [100000]"),
    "wrong type (get)": (lambda r: r.fmu.getInteger([r.vr["s_station[3]"]]),
                         "is not of type Integer"),
    "wrong type (set)": (lambda r: r.fmu.setInteger([r.vr["s_station[3]"]], [3]),
                         "is not of type Integer"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_each_refusal_is_the_same_on_both_paths(track, case):
    call, text = CASES[case]
    seen = {}
    for path in PATHS:
        inst = track(path)
        inst.fmu.setReal([inst.vr["s_station[1]"]], [25.0])
        seen[path] = inst.attempt(call, inst)
    raised, messages = seen["memory"]
    assert raised, f"{case}: fmpy did not raise on the memory path"
    assert len(messages) == 1 and text in messages[0], messages
    assert seen["memory"] == seen["python"]


def test_a_refused_value_is_not_stored(track):
    inst = track("memory")
    rows = [inst.vr["s_station[1]"], inst.vr["s_station[2]"], inst.vr["k_rail"]]
    inst.fmu.setReal(rows[:1], [25.0])
    before = inst.fmu.getReal(rows)
    inst.attempt(CASES["non-finite value"][0], inst)
    inst.attempt(CASES["parameter after initialisation"][0], inst)
    # the instance failed; none of the refused calls stored a value
    assert inst.fmu.getReal(rows) == before


def test_a_parameter_is_accepted_before_initialisation_ends(fmu_path, tmp_path):
    inst = _raw(fmu_path("Track"), tmp_path / "u", "memory", "track")
    inst.initialised({"k_rail": 1.0e8})
    assert inst.errors() == []
    assert inst.fmu.getReal([inst.vr["k_rail_L[1]"]]) == [1.0e8]  # Track: k_rail_L = k_rail
    inst.close()


def _drive(inst: LoggedFmu, steps: int, t0: float = 0.0) -> list[list[float]]:
    """Set the stations, step, read every Real output, ``steps`` times."""
    out = []
    ins = [inst.vr[f"s_station[{i}]"] for i in range(1, len(STATIONS) + 1)]
    for k in range(steps):
        t = t0 + k * H
        inst.fmu.setReal(ins, [s + 12.0 * t for s in STATIONS])
        inst.fmu.doStep(t, H)
        out.append(inst.fmu.getReal(inst.outputs))
    return out


def test_values_are_bit_identical_on_both_paths(track):
    runs = {path: _drive(track(path), 50) for path in PATHS}
    assert runs["memory"] == runs["python"]


@pytest.mark.parametrize("identifier", ["Track", "WheelRail", "Vehicle"])
def test_a_serialised_state_restores_into_another_instance(fmu_path, tmp_path, identifier):
    """A memory state (no pickle), moved to a second instance of the FMU, re-steps as
    the first instance does from it; a Python-path state restores there too."""
    fmu = fmu_path(identifier)
    insts = {p: _raw(fmu, tmp_path / p, p, f"{identifier.lower()}_{p}").initialised()
             for p in PATHS}
    other = _raw(fmu, tmp_path / "other", "memory", "other").initialised()
    for inst in insts.values():
        for k in range(20):
            inst.fmu.doStep(k * H, H)
    blobs = {}
    for p, inst in insts.items():
        state = inst.fmu.getFMUState()
        blobs[p] = inst.fmu.serializeFMUState(state)
        inst.fmu.freeFMUState(state)
    assert not bytes(blobs["memory"]).startswith(b"\x80")  # not a pickle
    expected = []
    for k in range(20, 40):
        insts["memory"].fmu.doStep(k * H, H)
        expected.append(insts["memory"].fmu.getReal(insts["memory"].outputs))
    for p in PATHS:
        other.fmu.setFMUState(other.fmu.deserializeFMUState(blobs[p]))
        again = []
        for k in range(20, 40):
            other.fmu.doStep(k * H, H)
            again.append(other.fmu.getReal(other.outputs))
        assert again == expected, p
    assert other.errors() == []
    for inst in (*insts.values(), other):
        inst.close()


def test_a_state_of_another_fmu_is_refused(fmu_path, tmp_path):
    track = _raw(fmu_path("Track"), tmp_path / "t", "memory", "track").initialised()
    vehicle = _raw(fmu_path("Vehicle"), tmp_path / "v", "memory", "vehicle").initialised()
    blob = track.fmu.serializeFMUState(track.fmu.getFMUState())
    raised, messages = vehicle.attempt(vehicle.fmu.deserializeFMUState, blob)
    assert raised
    assert "the FMU state is of another FMU or build" in messages[0], messages
    assert np.all(np.isfinite(vehicle.fmu.getReal(vehicle.outputs)))
    track.close()
    vehicle.close()


def _slave(name: str):
    """The Python slave object of the instance ``name`` (fmpy runs it in this process;
    the slaves of earlier tests are collected first: a freed slave waits in a
    reference cycle until the cyclic collector runs)."""
    import gc

    gc.collect()
    found = [o for o in gc.get_objects()
             if any(c.__name__ == "TrackSlave" for c in type(o).__mro__)
             and getattr(o, "instance_name", None) == name]
    assert len(found) == 1
    return found[0]


def _counting(fn, name: str, counts: dict[str, int]):
    def counted(*args):
        counts[name] = counts.get(name, 0) + 1
        return fn(*args)
    return counted


def test_the_memory_path_enters_python_once_per_step_only(track):
    """Counted on the slave itself: one output refresh per step (and after the restore
    of a state whose outputs were stale), no get, set or state call."""
    counts: dict[str, dict[str, int]] = {}
    for path in PATHS:
        inst = track(path, name=f"track_{path}")
        slave = _slave(f"track_{path}")
        n = counts[path] = {}
        for method in ("get_real", "set_real", "_get_fmu_state", "_set_fmu_state",
                       "_ensure_outputs"):
            setattr(slave, method, _counting(getattr(slave, method), method, n))
        state = inst.fmu.getFMUState()
        _drive(inst, 10)
        inst.fmu.setFMUState(state)
        inst.fmu.getReal(inst.outputs)  # stale at the snapshot (just initialised): a refresh
        inst.fmu.freeFMUState(state)
    assert counts["memory"] == {"_ensure_outputs": 11}
    assert counts["python"] == {"get_real": 11, "set_real": 10, "_get_fmu_state": 1,
                                "_set_fmu_state": 1, "_ensure_outputs": 11}


def test_after_a_reset_the_memory_path_reads_the_new_slave(track):
    """fmi2Reset makes a new slave: the runtime must take its memory, not keep the old
    one's (whose values would still read as plausible numbers)."""
    inst = track("memory")
    s1, kappa = inst.vr["s_station[1]"], inst.vr["kappa[1]"]
    inst.fmu.setReal([s1], [80.0])  # in the curve
    curved = inst.fmu.getReal([kappa])
    inst.fmu.reset()
    inst.initialised()
    inst.fmu.setReal([s1], [1.0])  # on the tangent
    assert inst.fmu.getReal([kappa, s1]) == [0.0, 1.0]
    assert curved[0] > 0.0
    assert inst.errors() == []
