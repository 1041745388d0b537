"""A failed get or set through a ValueBlock is a CoSimulationError, not an AttributeError.

The fake FMU is an fmpy-level stand-in: its ``fmi2GetReal``/``fmi2SetReal`` raise
fmpy's own ``FMICallException`` (what fmpy does for a status above warning), or
return normally after the FMU logged an error (what railcosim's setters do).
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from railcosim.orchestrator.cosim.fmu_instance import FmuInstance, Row, ValueBlock
from railcosim.orchestrator.errors import CoSimulationError

STATUS_ERROR = 3


class FailingFmu:
    """fmi2GetReal fails with fmi2Error; fmi2SetReal logs an error and returns OK."""

    component = 1234  # an address, as fmpy keeps it

    def __init__(self, inst: FmuInstance) -> None:
        self.inst = inst

    def fmi2GetReal(self, component, vr, n, values):  # noqa: N802 - FMI name
        self.inst.messages.append("y_ws: cannot evaluate")
        raise FMICallException("fmi2GetReal", STATUS_ERROR)

    def fmi2SetReal(self, component, vr, n, values):  # noqa: N802 - FMI name
        self.inst._errors.append("F_rail: value is NaN")  # the logger callback's doing
        return 0  # fmi2OK, as fmpy returns it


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


class StatusFmu:
    """fmpy-shaped: its ctypes functions (``_functions``) return ``status``; fmpy's own
    wrappers (the methods) raise ``FMICallException`` above warning, as fmpy's do."""

    component = 1234  # an address, as fmpy keeps it
    fmiCallLogger = None  # noqa: N815 - fmpy's name

    def __init__(self, status: int) -> None:
        names = ("fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2DoStep",
                 "fmi2GetFMUstate", "fmi2SetFMUstate")
        self.calls: list[str] = []
        self._functions = {n: self._raw(n, status) for n in names}
        for n in names:
            setattr(self, n, self._wrapped(n, status))

    def _raw(self, name: str, status: int):
        def fn(*args):
            self.calls.append(name)
            return status
        return fn

    def _wrapped(self, name: str, status: int):
        def fn(*args):
            if status > 1:
                raise FMICallException(name, status)
            return status
        return fn


def status_instance(status: int, *, through_fmpy: bool = False) -> FmuInstance:
    inst = fake_instance()
    inst._fmu = StatusFmu(status)
    if through_fmpy:  # fmpy's wrappers, as a host that logs the calls gets them
        inst._fmu.fmiCallLogger = print
    inst._overwrites_states = True
    inst._bind()
    return inst


def _attempts(inst: FmuInstance):
    """Every call of the step loop, each on a fresh failure state."""
    yield "get", lambda: ValueBlock(inst, ("y_ws",), "get").get()
    yield "set", lambda: ValueBlock(inst, ("F_rail",), "set").set()
    yield "do_step", lambda: inst.do_step(0.25, 5e-4)
    yield "get_state", lambda: inst.get_state(into=ctypes.c_void_p())
    yield "set_state", lambda: inst.set_state(ctypes.c_void_p(), 0.25)


@pytest.mark.parametrize("status", [2, 3, 4, 7])  # discard, error, fatal, illegal
def test_every_status_above_warning_fails_with_fmpys_message(status):
    """The step loop calls fmpy's ctypes functions directly: every status above
    warning raises, with the message fmpy's own wrapper gives (same function, status
    and label), and marks the instance failed."""
    direct, wrapped = status_instance(status), status_instance(status, through_fmpy=True)
    for (what, call), (_, via_fmpy) in zip(_attempts(direct), _attempts(wrapped), strict=True):
        direct.failed = wrapped.failed = False
        with pytest.raises(CoSimulationError) as got:
            call()
        with pytest.raises(CoSimulationError) as expected:
            via_fmpy()
        assert str(got.value) == str(expected.value), what
        assert f"failed with status {status} (" in str(got.value), what
        assert direct.failed, what
    assert len(direct._fmu.calls) == 5  # the direct path called the ctypes functions
    assert str(expected.value).startswith("vehicle: fmi2SetFMUstate at t = 0.25 s failed: "
                                          "fmi2SetFMUstate failed with status")


@pytest.mark.parametrize("status", [0, 1])  # ok, warning
def test_ok_and_warning_pass(status):
    inst = status_instance(status)
    for _what, call in _attempts(inst):
        call()
    assert not inst.failed and len(inst._fmu.calls) == 5


def test_an_error_logged_during_a_step_fails_it():
    inst = status_instance(0)
    inst._errors.append("do_step: bad input")
    with pytest.raises(CoSimulationError) as err:
        inst.do_step(0.25, 5e-4)
    assert str(err.value) == ("vehicle: fmi2DoStep at t = 0.25 s, h = 0.0005 s failed: error "
                              "logged by the FMU (FMU log: do_step: bad input)")
    with pytest.raises(CoSimulationError, match="instance failed earlier"):
        inst.do_step(0.25, 5e-4)
