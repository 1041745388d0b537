"""An fmpy ``FMU2Slave`` whose log messages are kept (tests/fmu/test_runtime.py,
tests/fmu/test_data_path.py)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any


class LoggedFmu:
    """An FMU unpacked into ``unpack``, not yet instantiated; ``messages`` collects
    ``(status, text)`` of every log message, ``vr`` maps names to value references."""

    def __init__(self, fmu: Path, unpack: Path, name: str = "inst") -> None:
        from fmpy import extract, fmi2, read_model_description
        from fmpy.fmi2 import FMU2Slave

        md = read_model_description(str(fmu))
        self.messages: list[tuple[int, str]] = []

        def log(_env, _name, status, _category, message):
            self.messages.append((status, message.decode()))

        self.cb = fmi2.fmi2CallbackFunctions()
        self.cb.logger = fmi2.fmi2CallbackLoggerTYPE(log)
        self.cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
        self.cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outputs = [v.valueReference for v in md.modelVariables
                        if v.causality == "output" and v.type == "Real"]
        self.identifier = md.coSimulation.modelIdentifier
        self.folder = Path(extract(str(fmu), str(unpack)))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(self.folder),
                             modelIdentifier=self.identifier, instanceName=name)

    def instantiate(self, data_path: str | None = None) -> LoggedFmu:
        """Instantiate (logging off: errors reach the logger regardless); ``data_path``:
        the runtime's RAILCOSIM_FMU_DATA_PATH for this instance (fixed at its first
        get, made here)."""
        old = os.environ.get("RAILCOSIM_FMU_DATA_PATH")
        if data_path is not None:
            os.environ["RAILCOSIM_FMU_DATA_PATH"] = data_path
        try:
            self.fmu.instantiate(loggingOn=False, callbacks=self.cb)
            if data_path is not None:
                self.fmu.getReal(self.outputs[:1])
        finally:
            if old is None:
                os.environ.pop("RAILCOSIM_FMU_DATA_PATH", None)
            else:
                os.environ["RAILCOSIM_FMU_DATA_PATH"] = old
        return self

    def initialised(self, params: dict[str, float] | None = None) -> LoggedFmu:
        """Set up at t = 0, set Real ``params`` in initialisation mode, leave it."""
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in (params or {}).items():
            self.fmu.setReal([self.vr[name]], [value])
        self.fmu.exitInitializationMode()
        return self

    def errors(self) -> list[str]:
        """The messages of status fmi2Error or worse."""
        return [m for s, m in self.messages if s >= 3]

    def error_text(self) -> str:
        return " | ".join(self.errors())

    def attempt(self, fn: Any, *args: Any) -> tuple[bool, list[str]]:
        """Call ``fn``: (whether fmpy raised, the error messages logged during the call)."""
        before = len(self.messages)
        try:
            fn(*args)
            raised = False
        except Exception:
            raised = True
        return raised, [m for s, m in self.messages[before:] if s >= 3]

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
