"""One FMU instance driven through fmpy's ``FMU2Slave``.

Variables are addressed by their table base names; a vector row (``y_ws``) is
read and written as a numpy array in one FMI call. Every failed FMI call becomes
a :class:`~railcosim.orchestrator.errors.CoSimulationError` naming the instance,
the FMI function, the time and the step, with the FMU's own log messages.

fmpy loads the FMU, binds its FMI functions (ctypes, with fmpy's argument and
result types) and makes every call outside the step loop. The calls of the step
loop (``fmi2GetReal``/``SetReal``/``GetInteger``, ``fmi2DoStep``,
``fmi2Get``/``SetFMUstate``) go to those same ctypes functions directly
(:func:`fmi_function`), on value-reference and value arrays allocated once, and
check the status here: a status above warning raises fmpy's own
``FMICallException`` (the same message as through fmpy's wrapper, which would
build a log line, look the function up by name and check the status per call).
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CoSimulationError
from .fmu_unpack import shared_unpack

_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<i>\d+)\]$")
_WARNING = 1  #: fmi2Warning: a status above it fails the call (as fmpy's wrapper has it)
#: when not None, :func:`fmi_function` counts every call of the functions it binds
#: (``benchmarks/bench_split.py`` sets it to count the FMI calls per step)
CALL_COUNTS: dict[str, int] | None = None


def fmi_function(fmu: Any, name: str) -> Callable[..., int]:
    """FMI function ``name`` of fmpy's ``fmu`` for the step loop, called with ctypes
    objects of the C types (``c_void_p`` component, ``c_size_t`` counts, ``c_double``
    times, ctypes arrays): the function fmpy bound, as a pointer without argument
    types (ctypes then converts nothing), which returns the status and raises
    nothing; the caller checks the status (:func:`status_error`). fmpy's own wrapper
    (which raises on a status above warning, returns the status otherwise and takes
    the same arguments) where it logs the calls (``fmiCallLogger``) or the object is
    not fmpy's."""
    functions = getattr(fmu, "_functions", None)
    if (not isinstance(functions, dict) or name not in functions
            or getattr(fmu, "fmiCallLogger", None) is not None):
        return getattr(fmu, name)  # fmpy's wrapper (counted at its _call)
    fn = functions[name]
    if isinstance(fn, ctypes._CFuncPtr):  # the same C function, its result an int status
        fn = type(fn)(ctypes.cast(fn, ctypes.c_void_p).value)
        fn.restype = ctypes.c_int
    counts = CALL_COUNTS
    if counts is None:
        return fn

    def counted(*args: Any) -> int:
        counts[name] = counts.get(name, 0) + 1
        return fn(*args)

    return counted


def status_error(function: str, status: int) -> Exception:
    """What fmpy raises for FMI function ``function`` returning ``status`` above warning."""
    from fmpy.fmi1 import FMICallException  # deferred: fmpy, only when an FMU is run

    return FMICallException(function=function, status=status)


@dataclass(frozen=True)
class Row:
    """A variable-table row as seen in a modelDescription."""

    name: str
    type: str
    causality: str
    unit: str | None
    vrs: tuple[int, ...]  # value references in element order
    vector: bool


def rows_of(model_description: Any) -> dict[str, Row]:
    """Group scalar variables ``x[1]..x[n]`` back into rows."""
    groups: dict[str, list[tuple[int, Any]]] = {}
    for var in model_description.modelVariables:
        m = _ELEMENT.match(var.name)
        base, idx = (m["base"], int(m["i"])) if m else (var.name, 0)
        groups.setdefault(base, []).append((idx, var))
    rows = {}
    for base, items in groups.items():
        items.sort(key=lambda t: t[0])
        first = items[0][1]
        rows[base] = Row(base, first.type, first.causality, getattr(first, "unit", None),
                         tuple(v.valueReference for _, v in items), items[0][0] > 0)
    return rows


def _check_archive(path: Path, identifier: str, instance_name: str) -> None:
    """The FMU holds its Python sources and a binary for this platform, or a clear error."""
    # deferred: fmpy, as in status_error
    from fmpy import platform, sharedLibraryExtension  # FMI 2.0 folder (linux64) and suffix

    with zipfile.ZipFile(path) as zf:
        names = set(zf.namelist())
    missing = [n for n in ("resources/slavemodule.txt",) if n not in names]
    if missing:
        raise CoSimulationError(
            f"{instance_name}: {path} is incomplete: no {', '.join(missing)} (a railcosim FMU "
            "carries its slave's Python sources in resources/; rebuild it with "
            "`railcosim build`)")
    binary = f"binaries/{platform}/{identifier}{sharedLibraryExtension}"
    if binary not in names:
        raise CoSimulationError(f"{instance_name}: {path} has no binary for this platform "
                                f"({binary} missing)")


def _finalize_stock_binary(dll: Any) -> None:
    """pythonfmu's stock binary frees its interpreter state twice at process exit
    unless ``finalizePythonInterpreter()`` runs after the instance is freed (safe in
    a Python host at any time; docs/interfaces.md, "What a host needs"). The
    railcosim runtime needs nothing."""
    if hasattr(dll, "railcosimRuntimeInfo") or not hasattr(dll, "finalizePythonInterpreter"):
        return
    dll.finalizePythonInterpreter.restype = None
    dll.finalizePythonInterpreter()


class FmuInstance:
    """An instantiated co-simulation FMU with row-level get/set and state handling."""

    def __init__(self, path: Path, instance_name: str, *, unzip_dir: Path | None = None,
                 logger: Callable[[str], None] | None = None) -> None:
        from fmpy import extract, read_model_description  # deferred: fmpy, as in status_error
        from fmpy.fmi2 import FMU2Slave  # deferred: fmpy

        self.path = Path(path)
        self.name = instance_name
        if not self.path.is_file():
            raise CoSimulationError(f"{instance_name}: FMU file {self.path} does not exist "
                                    "(run `railcosim build`)")
        try:
            self.md = read_model_description(str(self.path))
        except Exception as exc:
            raise CoSimulationError(f"{instance_name}: {self.path} is not a readable FMU "
                                    f"archive: {exc}") from exc
        self.rows = rows_of(self.md)
        _check_archive(self.path, self.md.coSimulation.modelIdentifier, instance_name)
        shared = shared_unpack(self.path) if unzip_dir is None else None
        self._unzip = shared or Path(extract(str(self.path), unzipdir=unzip_dir))
        self._owns_unzip = unzip_dir is None and shared is None
        self.messages: list[str] = []
        self._errors: list[str] = []
        self.failed = False
        self._logger = logger
        try:
            self._fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self._unzip),
                                  modelIdentifier=self.md.coSimulation.modelIdentifier,
                                  instanceName=instance_name)
        except Exception as exc:  # the library does not load (e.g. another platform's)
            raise CoSimulationError(f"{instance_name}: cannot load the binary of {self.path}: "
                                    f"{exc}") from exc
        self._callbacks = self._make_callbacks()
        # this host reports the FMUs' error messages from their log: no stderr copy
        os.environ.setdefault("RAILCOSIM_FMU_STDERR", "0")
        try:
            self._fmu.instantiate(loggingOn=True, callbacks=self._callbacks)
        except Exception as exc:
            detail = "; ".join(self._errors) or "; ".join(m for m in self.messages[-3:] if m)
            raise CoSimulationError(f"{instance_name}: fmi2Instantiate of {self.path} failed"
                                    + (f": {detail}" if detail else f" ({exc})")) from exc
        self.time = 0.0
        #: fmi2GetFMUstate overwrites a given state in place (the railcosim runtime
        #: does; pythonfmu's stock binary would leak it)
        self._overwrites_states = hasattr(self._fmu.dll, "railcosimRuntimeInfo")
        self._bind()

    def _bind(self) -> None:
        """The step loop's FMI functions (:func:`fmi_function`) and the component."""
        fmu = self._fmu
        self._component = ctypes.c_void_p(fmu.component)
        self._false = ctypes.c_int(0)  # fmi2False
        self._do_step_fn = fmi_function(fmu, "fmi2DoStep")
        self._get_state_fn = fmi_function(fmu, "fmi2GetFMUstate")
        self._set_state_fn = fmi_function(fmu, "fmi2SetFMUstate")

    # ------------------------------------------------------------------ logging
    def _make_callbacks(self) -> Any:
        """FMI callbacks whose logger keeps the FMU's messages for error reports."""
        from fmpy import fmi2  # deferred: fmpy, as in status_error

        def log(_env: Any, instance: bytes, status: int, category: bytes,
                message: bytes) -> None:
            text = message.decode(errors="replace") if message else ""
            self.messages.append(text)
            del self.messages[:-50]  # keep the most recent messages only
            if status >= 3:  # fmi2Error / fmi2Fatal: the call failed even if it returned OK
                self._errors.append(text)
            if self._logger is not None:
                self._logger(f"[{instance.decode(errors='replace') if instance else ''}] {text}")

        cb = fmi2.fmi2CallbackFunctions()
        cb.logger = fmi2.fmi2CallbackLoggerTYPE(log)
        cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
        cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
        return cb

    def _call(self, function: str, fn: Callable[..., Any], *args: Any, t: float | None = None,
              h: float | None = None) -> Any:
        """Call ``fn``; a non-OK status or an error logged during the call raises.

        railcosim FMUs never return ``fmi2Error`` from setters (their runtime cannot
        do so safely); they log the error instead, which is caught here.
        """
        if self.failed:
            raise CoSimulationError(f"{self.name}: {function}: instance failed earlier; "
                                    "not called again")
        self._errors.clear()
        failure: Exception | None = None
        try:
            result = fn(*args)
        except Exception as exc:
            failure = exc
        if failure is None and not self._errors:
            return result
        raise self.failure(function, failure, t=t, h=h) from failure

    def failure(self, function: str, failure: BaseException | None, *, t: float | None = None,
                h: float | None = None) -> CoSimulationError:
        """Mark the instance failed; the error naming instance, FMI function, t, h and the
        FMU's log (``failure``: what the call raised, None if it only logged an error)."""
        self.failed = True
        where = f"{self.name}: {function}"
        if t is not None:
            where += f" at t = {t:.9g} s"
        if h is not None:
            where += f", h = {h:.3g} s"
        detail = "; ".join(self._errors) or "; ".join(m for m in self.messages[-3:] if m)
        reason = str(failure) if failure is not None else "error logged by the FMU"
        return CoSimulationError(f"{where} failed: {reason}"
                                 + (f" (FMU log: {detail})" if detail else ""))

    # ------------------------------------------------------------------ lifecycle
    def setup(self, parameters: Mapping[str, Any] | None = None, start_time: float = 0.0) -> None:
        """Set parameters, enter and leave initialisation."""
        self._call("fmi2SetupExperiment", lambda: self._fmu.setupExperiment(startTime=start_time))
        self._call("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)
        for name, value in (parameters or {}).items():
            self.set(name, value)
        self._call("fmi2ExitInitializationMode", self._fmu.exitInitializationMode)
        self.time = start_time

    def row(self, name: str) -> Row:
        try:
            return self.rows[name]
        except KeyError:
            raise CoSimulationError(
                f"{self.name}: no variable {name!r}; has: {', '.join(sorted(self.rows))}"
            ) from None

    def set(self, name: str, value: Any) -> None:
        """Set a row (scalar or array)."""
        row = self.row(name)
        vrs = list(row.vrs)
        if row.type == "Real":
            vals = np.broadcast_to(np.asarray(value, dtype=float), (len(vrs),)).tolist()
            self._call(f"fmi2SetReal({name})", self._fmu.setReal, vrs, vals, t=self.time)
        elif row.type == "Integer":
            vals = np.broadcast_to(np.asarray(value, dtype=int), (len(vrs),)).tolist()
            self._call(f"fmi2SetInteger({name})", self._fmu.setInteger, vrs, vals, t=self.time)
        elif row.type == "Boolean":
            vals = np.broadcast_to(np.asarray(value, dtype=bool), (len(vrs),)).tolist()
            self._call(f"fmi2SetBoolean({name})", self._fmu.setBoolean, vrs, vals, t=self.time)
        else:
            vals = [str(value)] * len(vrs)
            self._call(f"fmi2SetString({name})", self._fmu.setString, vrs, vals, t=self.time)

    def get(self, name: str) -> np.ndarray | float | int | str:
        """Get a row: a numpy array for vectors, a scalar otherwise."""
        row = self.row(name)
        vrs = list(row.vrs)
        getter = {"Real": self._fmu.getReal, "Integer": self._fmu.getInteger,
                  "Boolean": self._fmu.getBoolean, "String": self._fmu.getString}[row.type]
        values = self._call(f"fmi2Get{row.type}({name})", getter, vrs, t=self.time)
        if row.type == "String":
            values = [v.decode() if isinstance(v, bytes) else v for v in values]
            return values if row.vector else values[0]
        arr = np.asarray(values)
        return arr if row.vector else arr[0].item()

    def get_many(self, names: list[str]) -> dict[str, Any]:
        return {n: self.get(n) for n in names}

    def block(self, names: list[str] | tuple[str, ...], kind: str = "get") -> ValueBlock:
        """A preallocated group of rows of one type for the hot loop (see :class:`ValueBlock`)."""
        return ValueBlock(self, tuple(names), kind)

    def output_rows(self) -> list[Row]:
        """Every output row, in modelDescription order."""
        return [r for r in self.rows.values() if r.causality == "output"]

    def _checked(self, function: str, fn: Callable[..., int], *args: Any,
                 t: float | None = None, h: float | None = None) -> None:
        """Call a step-loop FMI function (:func:`fmi_function`): a status above warning,
        an exception or an error the FMU logged during the call raises, as :meth:`_call`.

        No error list is cleared first: one that an FMU logged always fails its call
        and the instance, and a failed instance is not called again.
        """
        if self.failed:
            raise CoSimulationError(f"{self.name}: {function}: instance failed earlier; "
                                    "not called again")
        try:
            status = fn(*args)
        except Exception as exc:
            raise self.failure(function, exc, t=t, h=h) from exc
        if status > _WARNING:
            exc = status_error(function, status)
            raise self.failure(function, exc, t=t, h=h) from exc
        if self._errors:
            raise self.failure(function, None, t=t, h=h)

    def do_step(self, t: float, h: float) -> None:
        """``fmi2DoStep`` allowing a later rollback to ``t`` (no state set before: fmi2False)."""
        self._checked("fmi2DoStep", self._do_step_fn, self._component, ctypes.c_double(t),
                      ctypes.c_double(h), self._false, t=t, h=h)
        self.time = t + h

    def get_state(self, into: Any = None) -> Any:
        """``fmi2GetFMUstate``; ``into``: a state of this instance to overwrite (FMI 2.0
        allows it; done only by the railcosim runtime, else ``into`` is freed and a new
        state taken)."""
        if into is None:
            return self._call("fmi2GetFMUstate", self._fmu.getFMUState, t=self.time)
        if not self._overwrites_states:
            self.free_state(into)
            return self.get_state()
        self._checked("fmi2GetFMUstate", self._get_state_fn, self._component,
                      ctypes.byref(into), t=self.time)
        return into

    def set_state(self, state: Any, time: float) -> None:
        self._checked("fmi2SetFMUstate", self._set_state_fn, self._component, state, t=time)
        self.time = time

    def free_state(self, state: Any) -> None:
        self._call("fmi2FreeFMUstate", self._fmu.freeFMUState, state, t=self.time)

    def serialize_state(self, state: Any) -> bytes:
        return bytes(self._call("fmi2SerializeFMUstate", self._fmu.serializeFMUstate, state))

    def deserialize_state(self, data: bytes) -> Any:
        return self._call("fmi2DeSerializeFMUstate", self._fmu.deSerializeFMUstate, data)

    def close(self) -> None:
        """Terminate and free the instance; remove the extracted folder."""
        try:
            if not self.failed:
                self._fmu.terminate()
        except Exception:
            pass
        try:
            self._fmu.fmi2FreeInstance(self._fmu.component)
            _finalize_stock_binary(self._fmu.dll)
            self._fmu.freeLibrary()
        finally:
            if self._owns_unzip:
                shutil.rmtree(self._unzip, ignore_errors=True)

    def __enter__(self) -> FmuInstance:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


_CTYPES = {"Real": "fmi2Real", "Integer": "fmi2Integer", "Boolean": "fmi2Boolean"}
_DTYPES = {"Real": np.float64, "Integer": np.int32, "Boolean": np.int32}


class ValueBlock:
    """Rows of one FMU and one type read or written by a single FMI call.

    The value-reference and value arrays are ctypes arrays allocated once;
    :attr:`values` is a numpy view on the value array, so :meth:`get` fills it in
    place and :meth:`set` sends whatever the caller wrote into it. :meth:`view`
    gives the slice of one row. No Python objects are allocated per call beyond
    what ctypes itself needs.
    """

    def __init__(self, inst: FmuInstance, names: tuple[str, ...], kind: str) -> None:
        from fmpy import fmi2  # deferred: fmpy, as in status_error

        rows = [inst.row(n) for n in names]
        types = {r.type for r in rows}
        if len(types) > 1:
            raise ValueError(f"{inst.name}: block mixes types {sorted(types)}: {names}")
        self.type = types.pop() if types else "Real"
        if self.type not in _CTYPES:
            raise ValueError(f"{inst.name}: block of {self.type} rows is not supported")
        self.inst = inst
        self.names = names
        vrs = [vr for r in rows for vr in r.vrs]
        self.n = len(vrs)
        self._vr = (fmi2.fmi2ValueReference * max(self.n, 1))(*vrs)
        self._val = (getattr(fmi2, _CTYPES[self.type]) * max(self.n, 1))()
        self.values = np.ctypeslib.as_array(self._val)[: self.n]
        assert self.values.dtype == _DTYPES[self.type]
        self.slices: dict[str, slice] = {}
        pos = 0
        for r in rows:
            self.slices[r.name] = slice(pos, pos + len(r.vrs))
            pos += len(r.vrs)
        function = f"fmi2{'Get' if kind == 'get' else 'Set'}{self.type}"
        self._fn = fmi_function(inst._fmu, function)
        self._function = function
        self._component = ctypes.c_void_p(inst._fmu.component)
        self._n = ctypes.c_size_t(self.n)
        self._what = f"{function}({', '.join(names)})"

    def view(self, name: str) -> np.ndarray:
        """The slice of :attr:`values` holding row ``name`` (a view)."""
        return self.values[self.slices[name]]

    def _transfer(self) -> None:
        """The FMI call (:func:`fmi_function`); a failed one (status above warning, or
        an error the FMU logged) raises :class:`CoSimulationError` naming the rows and
        marks the instance failed."""
        inst = self.inst
        if inst.failed:
            raise CoSimulationError(f"{inst.name}: {self._what}: instance failed earlier; "
                                    "not called again")
        try:
            status = self._fn(self._component, self._vr, self._n, self._val)
        except Exception as exc:
            raise inst.failure(self._what, exc, t=inst.time) from exc
        if status > _WARNING:
            exc = status_error(self._function, status)
            raise inst.failure(self._what, exc, t=inst.time) from exc
        if inst._errors:
            raise inst.failure(self._what, None, t=inst.time)

    def get(self) -> np.ndarray:
        """Read all rows into :attr:`values` (one FMI call) and return it."""
        if self.n:
            self._transfer()
        return self.values

    def set(self) -> None:
        """Write :attr:`values` to the FMU (one FMI call)."""
        if self.n:
            self._transfer()
