"""Thin pythonfmu base slave shared by the railcosim FMUs.

A concrete slave only declares its variable table (``VARIABLES``) and these hooks:

``configure()``
    called on ``fmi2ExitInitializationMode``: read parameters from ``self.v``,
    validate them (raise :class:`FmuInputError` naming the parameter, value and
    allowed range) and build the pure model.
``step(t, h)``
    advance internal state over ``[t, t+h]`` with the inputs held.
``update_outputs()``
    write the outputs into ``self.v`` from the state (and, for direct
    feedthrough outputs, from the current inputs). Called lazily before an
    output is read after a step, a state restore, a parameter change or a change
    of an input some output depends on (the table's ``depends_on``).
``update_state_outputs()`` (optional)
    write only the outputs without any dependency (``depends_on`` empty); lets a
    master read them before the instant's inputs are all set without the
    feedthrough outputs being computed twice.
model state
    *all* internal state not held in ``self.v``, declared at class level as
    :class:`StateArray` fields (``x = StateArray((34,))``) and assigned as plain
    attributes: its values live in one memory block that the railcosim runtime
    copies for ``fmi2GetFMUstate`` without entering Python (slave_memory.py).
    Caches that a restore invalidates are :class:`Volatile` attributes. A slave
    may instead override ``model_state()`` / ``restore_model_state(state)``
    (a dict of its state); its snapshots then go through Python.

All values live in ``self.v``: one numpy array per table row (0-d for scalars).

Error policy (docs/interfaces.md, "Errors"). No exception leaves this class: a
non-finite Real input, a bad parameter or a failing model call is logged with
``fmi2Error`` naming the variable, the value and the allowed range; the bad value
is not stored; the instance is marked failed and refuses to step. The railcosim
runtime (fmus/runtime/railcosim_fmi2.c) returns ``fmi2Error`` from the call that
logged the error and keeps the instance valid (``fmi2FreeInstance`` is safe); it
reports any exception that still escapes a slave, with its Python message, in
the same way. pythonfmu's stock binary (the platforms without the railcosim
runtime) ignores logged errors, turns an escaped exception into ``fmi2Fatal``
and releases the instance's Python objects, after which further calls may crash
the host: there the failed instance's next ``fmi2DoStep`` returns ``fmi2Discard``
(``do_step`` returns False), the only non-OK status it returns safely.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String

from . import jit
from . import slave_memory as mem
from .slave_memory import CONFIGURED, DIRTY, FAILED, IN_INIT, STATE_STALE, StateArray, Volatile
from .slave_snapshot import PythonSnapshots
from .variables import ScalarView, Var, check_table, expand

__all__ = ["FmuInputError", "ModelSlave", "StateArray", "Volatile"]

_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}
_VARIABILITY = {
    "fixed": Fmi2Variability.fixed,
    "tunable": Fmi2Variability.tunable,
    "discrete": Fmi2Variability.discrete,
    "continuous": Fmi2Variability.continuous,
}
_TYPES = {"Real": (Real, np.float64), "Integer": (Integer, np.int64),
          "Boolean": (Boolean, np.bool_), "String": (String, object)}


@dataclass(frozen=True)
class _Access:
    """Checked positions and staleness effects of one list of value references."""

    pos: np.ndarray  # positions in the flat array of the type
    idx: np.ndarray  # the value references
    first_output: int  # index in the list of the first output (-1: none)
    reads_feedthrough: bool  # reading needs the outputs with direct feedthrough
    reads_state: bool  # reading needs outputs (maybe only those without feedthrough)
    sets_param: bool  # setting touches a parameter
    stales: bool  # setting a feedthrough input makes the feedthrough outputs stale


class FmuInputError(ValueError):
    """A parameter or input value outside its allowed range (names both)."""


class ModelSlave(mem.SharedFlags, PythonSnapshots, Fmi2Slave):
    """Base class: registers ``VARIABLES``, guards calls, captures full state.

    The flags and the memory the runtime shares come from :class:`~.slave_memory.SharedFlags`,
    the Python path of FMU states from :class:`~.slave_snapshot.PythonSnapshots`.
    """

    VARIABLES: ClassVar[tuple[Var, ...]] = ()
    #: set True by the railcosim runtime, which writes an instance's first error to
    #: stderr itself (fmus/runtime/fmu_report.c); pythonfmu's binary does not
    RUNTIME_REPORTS_STDERR: ClassVar[bool] = False

    def __init__(self, **kwargs: Any) -> None:
        self._flags = mem.new_flags()
        self._failed_text: str | None = None
        super().__init__(**kwargs)
        check_table(self.VARIABLES)
        self.v: dict[str, np.ndarray] = {}
        # Reals and Integers live in one flat array per type; each row of ``self.v``
        # is a view into it, so fmi2Get/SetReal move all requested values with one
        # numpy index (get_real/set_real below) instead of a Python call per scalar.
        # Rows must therefore be written in place (``v[name][...] = x``), never rebound.
        flat_size = {"Real": 0, "Integer": 0}
        for var in self.VARIABLES:
            if var.type in flat_size:
                flat_size[var.type] += var.size or 1
        # read-only mapping: the runtime holds the arrays' memory, never rebind them
        self._flat = MappingProxyType({
            "Real": np.zeros(flat_size["Real"]),
            "Integer": np.zeros(flat_size["Integer"], dtype=np.int64)})
        pos = {"Real": 0, "Integer": 0}
        #: the slice of its type's flat array that each Real / Integer row views
        self._flat_slice: dict[str, slice] = {}
        for var in self.VARIABLES:
            dtype = _TYPES[var.type][1]
            shape = () if var.size is None else (var.size,)
            n = var.size or 1
            if var.type in pos:
                k = pos[var.type]
                self._flat_slice[var.name] = slice(k, k + n)
                block = self._flat[var.type][k:k + n]
                arr = block.reshape(shape) if var.size is not None else block.reshape(())
                pos[var.type] += n
            else:
                arr = np.empty(shape, dtype=dtype)
            starts = var.start_values()
            arr[...] = starts[0] if var.size is None else np.asarray(starts, dtype=dtype)
            self.v[var.name] = arr
        # two staleness flags: ``_outputs_dirty`` for all outputs, ``_state_outputs_stale``
        # for those without direct feedthrough (the table's ``depends_on`` empty), which
        # only a step, a restore or a parameter change can make stale
        self._outputs_dirty = True
        self._state_outputs_stale = True
        self._plans: dict[tuple[str, tuple[int, ...]], _Access] = {}
        self._configured = False
        self._in_init = False
        # the model state the subclass declares (slave_memory.StateArray), in one block
        self._state_block, self._state_views = mem.state_block(type(self))
        n_vr = 0
        for sv in expand(self.VARIABLES):
            self._register(sv)
            n_vr += 1
        # value reference -> position in the flat array of its type (-1: other type)
        self._flat_pos = {t: np.full(n_vr, -1, dtype=np.int64) for t in self._flat}
        self._is_output = np.zeros(n_vr, dtype=bool)
        self._is_param = np.zeros(n_vr, dtype=bool)
        # setting one of these inputs makes the feedthrough outputs stale: the inputs
        # some output depends on at the same instant (the table's ``depends_on``, the
        # same direct feedthrough the modelDescription declares); other inputs only
        # act through the next step (parameters make every output stale)
        self._feedthrough_input = np.zeros(n_vr, dtype=bool)
        self._state_output = np.zeros(n_vr, dtype=bool)  # output without feedthrough
        feedthrough = {name for var in self.VARIABLES for name in var.depends_on}
        counters = {"Real": 0, "Integer": 0}
        #: rows outside the flat arrays (Boolean, String): captured one by one
        self._other_rows = {var.name for var in self.VARIABLES if var.type not in self._flat}
        self._vr_name: list[str] = []
        self._vr_unit: list[str] = []
        for sv in expand(self.VARIABLES):
            self._vr_name.append(sv.fmi_name)
            self._vr_unit.append(sv.var.unit)
            if sv.var.type in counters:
                self._flat_pos[sv.var.type][sv.value_reference] = counters[sv.var.type]
                counters[sv.var.type] += 1
            self._is_output[sv.value_reference] = sv.var.causality == "output"
            self._is_param[sv.value_reference] = sv.var.causality == "parameter"
            self._feedthrough_input[sv.value_reference] = (
                sv.var.causality == "input" and sv.var.name in feedthrough)
            self._state_output[sv.value_reference] = (
                sv.var.causality == "output" and not sv.var.depends_on)
        self._flags[mem.CAPS] = self._capabilities()

    def _capabilities(self) -> int:
        """The ``CAP_*`` bits of this class (slave_memory.py)."""
        cls = type(self)
        caps = 0 if self.update_state_outputs is None else mem.CAP_STATE_OUTPUTS
        others = [v for v in self.VARIABLES if v.type not in self._flat]
        if (cls.model_state is ModelSlave.model_state
                and cls.restore_model_state is ModelSlave.restore_model_state
                and all(v.causality == "parameter" for v in others)):
            caps |= mem.CAP_MEMORY_STATE  # no state outside the flat arrays and the block
        if others:
            caps |= mem.CAP_OTHER_ROWS
        return caps

    # ------------------------------------------------------------------ registration
    def _register(self, sv: ScalarView) -> None:
        var = sv.var
        cls = _TYPES[var.type][0]
        arr = self.v[var.name]
        idx = () if sv.index is None else sv.index
        is_output = var.causality == "output"

        def getter(arr: np.ndarray = arr, idx: Any = idx) -> Any:
            if is_output:
                self._ensure_outputs()
            value = arr[idx]
            return value.item() if isinstance(value, np.generic) else value

        # Per-scalar access serves pythonfmu's start values and the Boolean and String
        # calls; Reals and Integers go through the bulk get_/set_ methods below.
        setter = None
        if not is_output:
            def setter(value: Any, arr: np.ndarray = arr, idx: Any = idx,
                       var: Var = var, name: str = sv.fmi_name) -> None:
                if var.causality == "parameter" and self._initialized:
                    self._fail(self._fixed_parameter_message(name))
                    return
                arr[idx] = value
                self._outputs_dirty = self._state_outputs_stale = True
                if var.causality == "parameter" and self._in_init:
                    self._configured = False  # a provisional configuration is stale

        kwargs: dict[str, Any] = dict(
            causality=_CAUSALITY[var.causality],
            variability=_VARIABILITY[var.fmi_variability],
            getter=getter,
            setter=setter,
            description=var.description or None,
        )
        if var.causality in ("parameter", "input") or var.causality == "local":
            kwargs["start"] = sv.var.start_values()[sv.index or 0]
        self.register_variable(cls(sv.fmi_name, **kwargs), nested=False)

    # ------------------------------------------------------------------ bulk get/set
    def _access(self, kind: str, vrs: list[int]) -> _Access | None:
        """The checked access plan of one list of value references (cached per list).

        A master calls with the same few lists at every step, so the checks and
        index arrays are built once per distinct list.
        """
        key = (kind, tuple(vrs))
        acc = self._plans.get(key)
        if acc is not None:
            return acc
        idx = np.asarray(vrs, dtype=np.int64)
        if idx.size and (idx.min() < 0 or idx.max() >= self._is_output.size):
            self._fail(f"value reference out of range in {vrs!r}")
            return None
        pos = self._flat_pos[kind][idx]
        if np.any(pos < 0):
            bad = int(idx[np.argmax(pos < 0)])
            self._fail(f"value reference {bad} ({self._vr_name[bad]}) is not of type {kind}")
            return None
        out = self._is_output[idx]
        acc = _Access(
            pos=pos, idx=idx,
            first_output=int(np.argmax(out)) if out.any() else -1,
            reads_feedthrough=bool((out & ~self._state_output[idx]).any()),
            reads_state=bool(out.any()),
            sets_param=bool(self._is_param[idx].any()),
            stales=bool(self._feedthrough_input[idx].any()))
        if len(self._plans) > 256:
            self._plans.clear()
        self._plans[key] = acc
        return acc

    def _get_flat(self, kind: str, vrs: list[int]) -> list:
        acc = self._access(kind, vrs)
        if acc is None:
            return [0] * len(vrs)
        if acc.reads_feedthrough:
            self._ensure_outputs()
        elif acc.reads_state:
            self._ensure_state_outputs()
        return self._flat[kind][acc.pos].tolist()

    def get_real(self, vrs: list[int]) -> list[float]:
        return self._get_flat("Real", vrs)

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self._get_flat("Integer", vrs)

    def _set_flat(self, kind: str, vrs: list[int], values: list) -> None:
        acc = self._access(kind, vrs)
        if acc is None:
            return
        if acc.first_output >= 0:
            self._fail(f"variable {self._vr_name[acc.idx[acc.first_output]]} is an output; "
                       "it cannot be set")
            return
        if acc.sets_param and self._initialized:
            k = int(np.argmax(self._is_param[acc.idx]))
            self._fail(self._fixed_parameter_message(self._vr_name[acc.idx[k]]))
            return
        if kind == "Real":
            vals = np.asarray(values, dtype=float)
            if not math.isfinite(float(vals.sum())):  # one test; the slow path names it
                bad = ~np.isfinite(vals)
                if bad.any():
                    k = int(np.argmax(bad))
                    self._fail(f"variable {self._vr_name[acc.idx[k]]} = {float(vals[k])!r} is "
                               f"not finite; allowed: a finite value in "
                               f"{self._vr_unit[acc.idx[k]]}")
                    return
        else:
            vals = np.asarray(values, dtype=np.int64)
        self._flat[kind][acc.pos] = vals
        # mark the outputs this makes stale
        if self._in_init or acc.sets_param:
            self._outputs_dirty = self._state_outputs_stale = True
            if self._in_init and acc.sets_param:
                self._configured = False  # a provisional configuration is stale
        elif acc.stales:
            self._outputs_dirty = True

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        self._set_flat("Real", vrs, values)

    @staticmethod
    def _fixed_parameter_message(name: str) -> str:
        return (f"variable {name} is a parameter (variability fixed); it can be set only "
                "before fmi2ExitInitializationMode, not in step mode")

    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        self._set_flat("Integer", vrs, values)

    # ------------------------------------------------------------------ hooks
    def configure(self) -> None:  # pragma: no cover - overridden
        """Validate parameters and build the model (see module docstring)."""

    def step(self, t: float, h: float) -> None:  # pragma: no cover - overridden
        """Advance the internal state over [t, t+h] with inputs held."""

    def update_outputs(self) -> None:  # pragma: no cover - overridden
        """Write all outputs into ``self.v``."""

    #: optional hook: ``update_state_outputs()`` writes only the outputs without direct
    #: feedthrough (cheap; read before the inputs of the instant are all set). A slave
    #: without it has them written by :meth:`update_outputs`.
    update_state_outputs: Any = None

    def model_state(self) -> dict[str, Any]:
        """Internal state beyond ``self.v`` and the declared :class:`StateArray` fields.

        Prefer declaring the state (``x = StateArray((n,))`` at class level): a slave
        that overrides this hook is snapshotted through Python (slave_memory.py).
        """
        return {}

    def restore_model_state(self, state: dict[str, Any]) -> None:
        """Inverse of :meth:`model_state`."""

    # ------------------------------------------------------------------ FMI calls
    def _fail(self, message: str) -> None:
        """Log an error naming what went wrong and mark the instance failed.

        The first error is also written to the host process's stderr, unless
        ``RAILCOSIM_FMU_STDERR=0`` (railcosim's master, which reports the log itself):
        a host may drop FMU log messages (fmpy 0.3.32's container FMU does), and a
        failed instance must not fail silently.
        """
        text = f"{self.instance_name}: {message}"
        self.log(text, Fmi2Status.error)
        if self._failed is None:
            self._failed = message
            if (os.environ.get("RAILCOSIM_FMU_STDERR", "1") != "0"
                    and not self.RUNTIME_REPORTS_STDERR):
                print(f"FMU error: {text}", file=sys.stderr, flush=True)

    def _guarded(self, what: str, fn: Any, *args: Any) -> bool:
        """Run ``fn``; on any exception log it, mark failed, return False."""
        try:
            fn(*args)
            return True
        except FmuInputError as exc:
            self._fail(f"{what}: {exc}")
        except Exception as exc:  # noqa: BLE001 - nothing may reach the C++ runtime
            self._fail(f"{what} failed: {type(exc).__name__}: {exc}")
        return False

    # The per-step entries below (_ensure_*, do_step) read and write the flags
    # through ``self._flags`` directly (slave_memory.py): the same state as the
    # properties (``_outputs_dirty`` ...), without a property call per test.
    def _refresh_outputs(self) -> None:
        self.update_outputs()
        flags = self._flags
        flags[DIRTY] = flags[STATE_STALE] = 0

    def _refresh_state_outputs(self) -> None:
        self.update_state_outputs()
        self._flags[STATE_STALE] = 0

    def _ensure_state_outputs(self) -> None:
        """Bring the outputs without feedthrough up to date (see ``update_state_outputs``)."""
        flags = self._flags
        if self.update_state_outputs is None or flags[IN_INIT]:
            self._ensure_outputs()
        elif (flags[CONFIGURED] and not flags[FAILED] and flags[STATE_STALE]
              and flags[DIRTY]):
            self._guarded("update outputs", self._refresh_state_outputs)

    def _ensure_outputs(self) -> None:
        """Bring the outputs up to date before they are read.

        In initialisation mode the model is configured provisionally from the
        parameters set so far, and the outputs are computed from the current
        inputs, so a master that propagates initial values (FMI 2.0
        ``InitialUnknowns``; libcosim does) sees consistent ones. A failure there
        is only a warning (inputs may not be consistent yet, e.g. zero wheel
        loads); the final configuration happens on exit.
        """
        flags = self._flags
        if flags[FAILED]:
            return
        if flags[IN_INIT]:
            try:
                if not self._configured:
                    self.configure()
                    self._configured = True
                    self._outputs_dirty = True
                if self._outputs_dirty:
                    self._refresh_outputs()
            except Exception as exc:  # noqa: BLE001 - nothing may reach the C++ runtime
                self.log(f"{self.instance_name}: initial outputs not available yet "
                         f"({type(exc).__name__}: {exc}); start values returned",
                         Fmi2Status.warning)
            return
        if flags[CONFIGURED] and flags[DIRTY]:
            self._guarded("update outputs", self._refresh_outputs)

    def enter_initialization_mode(self) -> None:
        self._in_init = True

    def exit_initialization_mode(self) -> None:
        self._in_init = False
        self._initialized = True
        self._configured = False
        if self._guarded("exit initialization mode", self.configure):
            self._configured = True
            self._outputs_dirty = self._state_outputs_stale = True
        note = jit.take_note()  # the kernel cache's one-time note, decided in configure
        if note is not None:
            self.log(f"{self.instance_name}: {note[0]}",
                     Fmi2Status.warning if note[1] else Fmi2Status.ok)

    def do_step(self, current_time: float, step_size: float) -> bool:
        flags = self._flags
        if (flags[CONFIGURED] and not flags[FAILED] and 0.0 < step_size < math.inf
                and self._guarded("do_step", self.step, float(current_time),
                                  float(step_size))):
            flags[DIRTY] = flags[STATE_STALE] = 1
            # A contact-mode change or any event is signalled through outputs, never by
            # returning False (pythonfmu would mark the instance terminated for good).
            return True
        return self._refuse_step(step_size)

    def _refuse_step(self, step_size: float) -> bool:
        """A step :meth:`do_step` cannot take: the first error names why (not
        initialised, a step size that is not finite and positive, or the step's own
        failure, already logged), then the refusal is logged; False (fmi2Discard)."""
        if self._failed is None and not self._configured:
            self._fail("do_step called before a successful exit_initialization_mode")
        if self._failed is None and not (math.isfinite(step_size) and step_size > 0.0):
            self._fail(f"communication step size {step_size!r} s; allowed: finite and > 0")
        self.log(f"{self.instance_name}: refusing to step after an error: {self._failed}",
                 Fmi2Status.error)
        return False  # fmi2Discard: the instance is terminated (pythonfmu semantics)
