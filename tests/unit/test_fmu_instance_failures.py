"""A failed get or set through a ValueBlock is a CoSimulationError, not an AttributeError.

The fake FMU is an fmpy-level stand-in: its ``fmi2GetReal``/``fmi2SetReal`` raise
fmpy's own ``FMICallException`` (what fmpy does for a status above warning), or
return normally after the FMU logged an error (what railcosim's setters do).
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from railcosim.orchestrator.cosim.fmu_instance import FmuInstance, Row, ValueBlock
from railcosim.orchestrator.errors import CoSimulationError

STATUS_ERROR = 3


class FailingFmu:
    """fmi2GetReal fails with fmi2Error; fmi2SetReal logs an error and returns OK."""

    component = object()

    def __init__(self, inst: FmuInstance) -> None:
        self.inst = inst

    def fmi2GetReal(self, component, vr, n, values):  # noqa: N802 - FMI name
        self.inst.messages.append("y_ws: cannot evaluate")
        raise FMICallException("fmi2GetReal", STATUS_ERROR)

    def fmi2SetReal(self, component, vr, n, values):  # noqa: N802 - FMI name
        self.inst._errors.append("F_rail: value is NaN")  # the logger callback's doing


def fake_instance() -> FmuInstance:
    inst = FmuInstance.__new__(FmuInstance)  # no FMU file: only what ValueBlock uses
    inst.name, inst.time, inst.failed = "vehicle", 0.25, False
    inst.messages, inst._errors = [], []
    inst.rows = {"y_ws": Row("y_ws", "Real", "output", "m", (0, 1, 2, 3), True),
                 "F_rail": Row("F_rail", "Real", "input", "N", (4, 5), True)}
    inst._fmu = FailingFmu(inst)
    return inst


def test_failed_get_names_instance_function_time_and_log():
    inst = fake_instance()
    blk = ValueBlock(inst, ("y_ws",), "get")
    with pytest.raises(CoSimulationError) as err:
        blk.get()
    msg = str(err.value)
    assert msg.startswith("vehicle: fmi2GetReal(y_ws) at t = 0.25 s failed: "
                          "fmi2GetReal failed with status 3 (error).")
    assert "y_ws: cannot evaluate" in msg
    assert inst.failed
    with pytest.raises(CoSimulationError, match="instance failed earlier"):
        blk.get()


def test_error_logged_during_set_fails_the_set():
    inst = fake_instance()
    blk = ValueBlock(inst, ("F_rail",), "set")
    blk.values[:] = np.nan
    with pytest.raises(CoSimulationError) as err:
        blk.set()
    assert str(err.value) == ("vehicle: fmi2SetReal(F_rail) at t = 0.25 s failed: error "
                              "logged by the FMU (FMU log: F_rail: value is NaN)")
    assert inst.failed
