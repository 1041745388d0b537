"""Run railcosim FMUs in libcosim (libcosimpy), an independent C++ FMI master.

Used by the FMU tests to show the FMUs work outside railcosim's own master (tests/fmu,
docs/interfaces.md "Other masters"). libcosim's fixed-step algorithm is a Jacobi
scheme: at each step every FMU is stepped with the inputs transferred after the
previous step.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from railcosim.orchestrator.cosim.connections import Connection
from railcosim.orchestrator.cosim.fmu_instance import Row, rows_of
from railcosim.orchestrator.errors import CoSimulationError


class LibcosimSystem:
    """FMUs added to one libcosim execution with a fixed step ``step`` [s]."""

    def __init__(self, fmus: Mapping[str, tuple[Path, Mapping[str, Any]]], step: float,
                 connections: Iterable[Connection] = (), *, quiet: bool = True) -> None:
        from fmpy import read_model_description
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimManipulator import CosimManipulator
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave

        if quiet:
            log_output_level(CosimLogLevel.WARNING)
        self.step_size = float(step)
        self._ns = int(round(step * 1e9))
        self.execution = CosimExecution.from_step_size(step_size=self._ns)
        self.index: dict[str, int] = {}
        self.rows: dict[str, dict[str, Row]] = {}
        self._keep: list[Any] = []
        for role, (path, params) in fmus.items():
            path = Path(path)
            if not path.is_file():
                raise CoSimulationError(f"libcosim: {role}: FMU {path} does not exist")
            slave = CosimLocalSlave(fmu_path=str(path.resolve()), instance_name=role)
            self._keep.append(slave)
            idx = self.execution.add_local_slave(local_slave=slave)
            if idx < 0:
                raise CoSimulationError(f"libcosim: {role}: could not add {path}")
            self.index[role] = idx
            self.rows[role] = rows_of(read_model_description(str(path)))
            for name, value in params.items():
                self._initial(role, name, value)
        for c in connections:
            self._connect(c)
        self.manipulator = CosimManipulator.create_override()
        self.execution.add_manipulator(manipulator=self.manipulator)
        self.observer = CosimObserver.create_last_value()
        self.execution.add_observer(observer=self.observer)
        self.n_steps = 0

    def _row(self, role: str, name: str) -> Row:
        try:
            return self.rows[role][name]
        except KeyError:
            raise CoSimulationError(f"libcosim: {role} has no variable {name!r}") from None

    def _initial(self, role: str, name: str, value: Any) -> None:
        row, idx, ex = self._row(role, name), self.index[role], self.execution
        values = np.broadcast_to(np.asarray(value, dtype=object), (len(row.vrs),))
        setter = {"Real": (ex.real_initial_value, float),
                  "Integer": (ex.integer_initial_value, int),
                  "Boolean": (ex.boolean_initial_value, bool),
                  "String": (ex.string_initial_value, str)}[row.type]
        for vr, v in zip(row.vrs, values, strict=True):
            if not setter[0](idx, vr, setter[1](v)):
                raise CoSimulationError(f"libcosim: {role}.{name}: initial value {v!r} refused")

    def _connect(self, c: Connection) -> None:
        out_row, in_row = self._row(c.source, c.output), self._row(c.target, c.input)
        connect = {"Real": self.execution.connect_real_variables,
                   "Integer": self.execution.connect_integer_variables}[out_row.type]
        for ovr, ivr in zip(out_row.vrs, in_row.vrs, strict=False):
            connect(self.index[c.source], ovr, self.index[c.target], ivr)

    def set(self, role: str, name: str, value: Any) -> None:
        """Override an input (held until changed)."""
        row = self._row(role, name)
        vals = np.broadcast_to(np.asarray(value, dtype=float), (len(row.vrs),)).tolist()
        self.manipulator.slave_real_values(self.index[role], list(row.vrs), vals)

    def step(self, n: int = 1) -> None:
        if not self.execution.step(step_count=n):
            raise CoSimulationError(f"libcosim: step {self.n_steps + 1} failed")
        self.n_steps += n

    @property
    def time(self) -> float:
        return self.n_steps * self._ns * 1e-9

    def get(self, role: str, name: str) -> np.ndarray:
        row = self._row(role, name)
        idx = self.index[role]
        if row.type == "Integer":
            return np.asarray(self.observer.last_integer_values(idx, list(row.vrs)))
        return np.asarray(self.observer.last_real_values(idx, list(row.vrs)))
