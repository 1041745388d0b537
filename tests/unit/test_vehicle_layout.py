"""The Vehicle's array layouts (layout.py) against its variable table.

Every position is derived from names; these tests hold the names to the table the
FMU registers (interface.VARIABLES): each state is an output of the table,
the kernels' held inputs are one contiguous run of it in table order, every output
the element rows write is an output of the table, and the sizes are the structural
ones (4 wheelsets, 2 trucks, 7 stations).
"""

from __future__ import annotations

import numpy as np

from railcosim.fmus.vehicle import layout as L
from railcosim.fmus.vehicle.interface import VARIABLES

_VAR = {v.name: v for v in VARIABLES}


def test_every_state_is_an_output_of_the_table():
    assert len(L.STATE_NAMES) == L.N_STATES == 34
    assert L.N_POS == 15
    for name, n in L.STATE_ROWS:
        var = _VAR[name]
        assert var.causality == "output"
        assert (var.size or 1) == n
    # the rates follow the positions in the same order
    for (q, v) in L.COORDINATES:
        assert L.STATE[v].start - L.STATE[q].start == L.N_POS


def test_the_held_inputs_are_one_contiguous_run_of_the_table():
    inputs = [v.name for v in VARIABLES if v.causality == "input"]
    names = [name for name, _ in L.INPUT_ROWS]
    first = inputs.index(names[0])
    assert inputs[first:first + len(names)] == names
    assert L.N_INPUTS == sum((_VAR[n].size or 1) for n in names)
    stations = [n for n in names if _VAR[n].size == L.N_STATIONS]
    assert stations == ["kappa", "dkappa_ds", "phi_se", "dphi_se_ds"]


def test_the_element_outputs_are_outputs_of_the_table():
    for name, n in L.OUTPUT_ROWS:
        assert _VAR[name].causality == "output" and _VAR[name].size == n
    assert L.N_OUTPUTS == sum(n for _, n in L.OUTPUT_ROWS)
    rows = np.zeros(L.N_ROWS, dtype=int)
    for block in (L.ROW_PY, L.ROW_PZ, L.ROW_SY, L.ROW_SX, L.ROW_FZ, L.ROW_B2, L.ROW_S2):
        rows[block] += 1
    assert (rows == 1).all()  # the element rows partition 0 .. N_ROWS


def test_stations_and_parameters():
    assert (L.ST_WS, L.ST_T, L.ST_C) == (slice(0, 4), slice(4, 6), 6)
    assert L.WS_PER_TRUCK == 2
    assert len(set(L.PARAMETERS)) == len(L.PARAMETERS)
