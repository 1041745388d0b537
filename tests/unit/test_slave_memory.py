"""The memory a slave shares with the runtime (fmus/common/slave_memory.py): declared
state fields live in one block whose copy is the whole model state; flags keep the
slave's attribute names; Volatile caches drop at a restore."""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.fmus.common import slave_memory as mem
from railcosim.fmus.track.irregular_slave import TrackIrregularSlave
from railcosim.fmus.track.slave import TrackSlave
from railcosim.fmus.vehicle.slave import VehicleSlave
from railcosim.fmus.wheelrail.slave import WheelRailSlave

SLAVES = [TrackSlave, TrackIrregularSlave, WheelRailSlave, VehicleSlave]


def _address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


@pytest.mark.parametrize("cls", SLAVES)
def test_each_fmu_keeps_its_whole_state_in_memory(cls):
    """No FMU of the project overrides model_state: its snapshots are memory copies."""
    slave = cls(instance_name="s")
    assert slave._flags[mem.CAPS] & mem.CAP_MEMORY_STATE


def test_assignment_copies_into_the_block_and_the_view_stays():
    slave = VehicleSlave(instance_name="v")
    where = _address(slave.x)
    slave.x = np.arange(34.0)
    slave.t_now = 0.25
    assert _address(slave.x) == where  # the runtime's pointer stays valid
    assert slave.x[33] == 33.0 and slave.t_now == 0.25 and isinstance(slave.t_now, float)
    snapshot = slave._state_block.copy()
    slave.x = np.zeros(34)
    slave.t_now = 9.0
    slave._state_block[...] = snapshot  # what the runtime's restore does
    assert slave.x[33] == 33.0 and slave.t_now == 0.25


def test_an_optional_field_reads_none_until_set():
    slave = TrackIrregularSlave(instance_name="t")
    assert slave.s_prev is None
    slave.s_prev = np.array([1.0, 2.0, 3.0, 4.0])
    snapshot = slave._state_block.copy()
    slave.s_prev = None
    assert slave.s_prev is None
    slave._state_block[...] = snapshot
    np.testing.assert_array_equal(slave.s_prev, [1.0, 2.0, 3.0, 4.0])


def test_a_volatile_cache_drops_at_a_restore():
    slave = WheelRailSlave(instance_name="w")
    slave._last = ("evaluation",)
    assert slave._last == ("evaluation",)
    slave._flags[mem.RESTORES] += 1  # the runtime's restore (and _set_fmu_state) count
    assert slave._last is None


def test_flags_are_the_slave_attributes():
    slave = TrackSlave(instance_name="t")
    slave._outputs_dirty = False
    slave._in_init = True
    assert slave._flags[mem.DIRTY] == 0 and slave._flags[mem.IN_INIT] == 1
    slave._failed = "broken"
    assert slave._flags[mem.FAILED] == 1 and slave._failed == "broken"


def test_the_python_state_holds_the_block():
    """pythonfmu's binary snapshots through _get_fmu_state: the block is in it."""
    slave = VehicleSlave(instance_name="v")
    slave.x = np.ones(34)
    state = slave._get_fmu_state()
    slave.x = np.zeros(34)
    slave._set_fmu_state(state)
    np.testing.assert_array_equal(slave.x, np.ones(34))
