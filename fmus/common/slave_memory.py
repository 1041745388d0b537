"""The memory a railcosim slave shares with the C runtime (docs/interfaces.md,
"The runtime's data path").

The railcosim runtime (fmus/runtime/railcosim_fmi2.c) moves per-step data without
entering Python: it reads and writes the slave's flat value arrays, its
per-value-reference tables, a small array of flags and the *state block* directly,
through the buffer protocol. This module defines that memory; the slave base
(:mod:`.slave_base`) owns one of each per instance. The C side mirrors the
constants below (``RC_*`` there); :data:`TABLES_VERSION` changes with any of them.

Flags (:data:`N_FLAGS` int64 slots in an ``array.array``): the slave reads and
writes them through properties (``_outputs_dirty`` ...), so its Python code keeps
its attribute spelling; the runtime reads them to decide whether a read needs the
slave's ``_ensure_outputs`` and writes them on a fast set or a restore. The first
:data:`N_STATE_FLAGS` slots are part of an FMU state, the others are the instance's
mode and capabilities.

Model state (:class:`StateArray`): each slave declares the arrays and scalars of
its complete model state at class level; their values live in one contiguous
``uint8`` block per instance, so a snapshot is a copy of the flat arrays, the
block and the state flags (``fmi2GetFMUstate``: a ``memcpy`` in the runtime).
Assigning ``self.x = value`` copies ``value`` into the block (the attribute always
reads the block's view); a rebinding would leave the runtime copying stale
memory, so none of these buffers is ever replaced. :class:`Volatile` marks a
cache that every restore invalidates (it reads None afterwards) without any
Python call in the restore.
"""

from __future__ import annotations

from array import array
from typing import Any

import numpy as np

#: version of the layout below; the runtime uses the tables only if it matches
TABLES_VERSION = 1

# ---------------------------------------------------------------- flags (int64 slots)
DIRTY = 0  #: some output is stale (``_outputs_dirty``)
STATE_STALE = 1  #: the outputs without feedthrough are stale (``_state_outputs_stale``)
CONFIGURED = 2  #: the model is built (``_configured``)
FAILED = 3  #: the instance failed (``_failed`` is not None)
IN_INIT = 4  #: in initialisation mode (``_in_init``)
INITIALIZED = 5  #: ``exit_initialization_mode`` was called (step mode or later)
RESTORES = 6  #: FMU-state restores so far (invalidates :class:`Volatile` caches)
CAPS = 7  #: capability bits below (constant per class)
N_FLAGS = 8
#: the flags an FMU state holds (DIRTY, STATE_STALE, CONFIGURED; the others are the
#: instance's: a restore never clears a failure, as ``_set_fmu_state`` never did)
N_STATE_FLAGS = 3

CAP_STATE_OUTPUTS = 1  #: the slave has ``update_state_outputs``
CAP_MEMORY_STATE = 2  #: its whole state is memory: flat arrays, state block, flags
CAP_OTHER_ROWS = 4  #: it has String/Boolean parameters: Python snapshots until initialised

# ---------------------------------------------------------------- per value reference
VR_OUTPUT = 1
VR_PARAMETER = 2
VR_FEEDTHROUGH_INPUT = 4  #: an input some output depends on at the same instant
VR_STATE_OUTPUT = 8  #: an output without direct feedthrough


def new_flags() -> array:
    """The flags of one instance: all zero (fixed size: never appended to)."""
    return array("q", bytes(8 * N_FLAGS))


def flag_property(slot: int, doc: str) -> property:
    """A boolean attribute stored in flag ``slot`` of ``self._flags``."""

    def get(self: Any) -> bool:
        return self._flags[slot] != 0

    def put(self: Any, value: bool) -> None:
        self._flags[slot] = 1 if value else 0

    return property(get, put, doc=doc)


def vr_bits(is_output: np.ndarray, is_param: np.ndarray, feedthrough_input: np.ndarray,
            state_output: np.ndarray) -> np.ndarray:
    """The per-value-reference bits (``VR_*``) of the slave's boolean tables."""
    bits = (is_output * VR_OUTPUT + is_param * VR_PARAMETER
            + feedthrough_input * VR_FEEDTHROUGH_INPUT + state_output * VR_STATE_OUTPUT)
    return np.ascontiguousarray(bits, dtype=np.uint8)


class SharedFlags:
    """Mixin of the slave base: its staleness and mode flags as attributes stored in
    ``self._flags`` (which ``__init__`` must create first, :func:`new_flags`), and the
    tables the runtime asks for."""

    _flags: array
    _failed_text: str | None

    _outputs_dirty = flag_property(DIRTY, "some output is stale")
    _state_outputs_stale = flag_property(
        STATE_STALE, "the outputs without direct feedthrough are stale")
    _configured = flag_property(CONFIGURED, "the model is built")
    _in_init = flag_property(IN_INIT, "in initialisation mode")
    _initialized = flag_property(
        INITIALIZED, "exit_initialization_mode was called: parameters are fixed")

    @property
    def _failed(self) -> str | None:
        """The first error's message once the instance failed, else None."""
        return self._failed_text if self._flags[FAILED] else None

    @_failed.setter
    def _failed(self, message: str | None) -> None:
        self._failed_text = message
        self._flags[FAILED] = 0 if message is None else 1

    def _runtime_tables(self: Any) -> tuple:
        """The memory the railcosim runtime reads and writes, in the order it expects
        (its RC_BUF_*); called once per instance."""
        self._vr_bits = vr_bits(self._is_output, self._is_param, self._feedthrough_input,
                                self._state_output)
        return (TABLES_VERSION, self._flat["Real"], self._flat["Integer"],
                self._flat_pos["Real"], self._flat_pos["Integer"], self._vr_bits,
                self._flags, self._state_block)


# ---------------------------------------------------------------- model state
class StateArray:
    """An array (or, with ``shape=()``, a scalar) of a slave's model state.

    Declared at class level (``x = StateArray((34,))``); each instance keeps the
    value in its state block. Reading gives the block's view (a scalar: a Python
    number); assigning copies into it (``optional``: None is allowed and read back).
    """

    def __init__(self, shape: tuple[int, ...] = (), dtype: Any = np.float64, *,
                 optional: bool = False) -> None:
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self.optional = optional
        self.name = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    @property
    def nbytes(self) -> int:
        """Bytes in the block, presence word included (a multiple of 8)."""
        n = self.dtype.itemsize * int(np.prod(self.shape, dtype=np.int64))
        return -(-n // 8) * 8 + (8 if self.optional else 0)

    def __get__(self, obj: Any, objtype: Any = None) -> Any:
        if obj is None:
            return self
        view, present = obj._state_views[self.name]
        if present is not None and not present[()]:
            return None
        return view.item() if not self.shape else view

    def __set__(self, obj: Any, value: Any) -> None:
        view, present = obj._state_views[self.name]
        if value is None:
            if present is None:
                raise TypeError(f"{type(obj).__name__}.{self.name}: None is not allowed "
                                "(declare StateArray(..., optional=True))")
            present[()] = 0
            return
        view[...] = value
        if present is not None:
            present[()] = 1


class Volatile:
    """A cache attribute that reads None after every FMU-state restore.

    For memos the state does not hold (the runtime restores memory only): the value
    is kept with the restore count at assignment and is dropped once it changed.
    """

    def __init__(self) -> None:
        self.key = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.key = f"_volatile_{name}"

    def __get__(self, obj: Any, objtype: Any = None) -> Any:
        if obj is None:
            return self
        value, epoch = obj.__dict__.get(self.key, (None, -1))
        return value if epoch == obj._flags[RESTORES] else None

    def __set__(self, obj: Any, value: Any) -> None:
        obj.__dict__[self.key] = (value, obj._flags[RESTORES])


def state_fields(cls: type) -> list[StateArray]:
    """The :class:`StateArray` declarations of ``cls`` and its bases, base first."""
    seen: dict[str, StateArray] = {}
    for klass in reversed(cls.__mro__):
        for name, attr in vars(klass).items():
            if isinstance(attr, StateArray):
                seen.pop(name, None)
                seen[name] = attr
    return list(seen.values())


def state_block(cls: type) -> tuple[np.ndarray, dict[str, tuple[np.ndarray, Any]]]:
    """A zeroed state block for one instance of ``cls`` and each field's views
    ``(value, presence or None)``; every field starts 8-byte aligned."""
    fields = state_fields(cls)
    block = np.zeros(max(8, sum(f.nbytes for f in fields)), dtype=np.uint8)
    views: dict[str, tuple[np.ndarray, Any]] = {}
    offset = 0
    for f in fields:
        n = f.dtype.itemsize * int(np.prod(f.shape, dtype=np.int64))
        value = block[offset:offset + n].view(f.dtype).reshape(f.shape)
        present = None
        if f.optional:
            at = offset + f.nbytes - 8
            present = block[at:at + 8].view(np.int64).reshape(())
        views[f.name] = (value, present)
        offset += f.nbytes
    return block, views
