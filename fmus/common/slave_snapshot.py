"""The Python path of a railcosim slave's FMU state (slave_base.py).

pythonfmu's binary, and the railcosim runtime for a slave whose state is not all
in its shared memory (slave_memory.py), snapshot through ``_get_fmu_state`` /
``_set_fmu_state`` and serialise with pickle. The snapshot holds the flat arrays,
the rows outside them (Boolean, String), the state block, the staleness flags and
whatever ``model_state()`` returns.
"""

from __future__ import annotations

import copy
import pickle
from typing import Any

import numpy as np

from .slave_memory import RESTORES


def _copied(state: dict[str, Any]) -> dict[str, Any]:
    """A copy of a model-state dict that shares nothing mutable with it.

    Arrays are copied, immutable scalars kept, anything else deep-copied.
    """
    out: dict[str, Any] = {}
    for k, v in state.items():
        if isinstance(v, np.ndarray):
            out[k] = v.copy()
        elif v is None or isinstance(v, (bool, int, float, str, bytes, np.generic)):
            out[k] = v
        else:
            out[k] = copy.deepcopy(v)
    return out


class PythonSnapshots:
    """Mixin of the slave base: pythonfmu's FMU-state hooks over all of the slave's
    state (pythonfmu's own snapshot covers only the registered variables)."""

    def _get_fmu_state(self: Any) -> dict[str, Any]:
        state: dict[str, Any] = {
            # Reals and Integers: the two flat arrays every row is a view of
            "flat": {k: a.copy() for k, a in self._flat.items()},
            "v": {k: a.copy() for k, a in self.v.items() if k in self._other_rows},
            "block": self._state_block.copy(),  # the declared model state (StateArray)
            "configured": self._configured,
            "dirty": self._outputs_dirty,
            "state_stale": self._state_outputs_stale,
            "failed": self._failed,
            "model": {},
        }
        if self._configured:
            self._guarded("get FMU state", lambda: state.update(
                model=_copied(self.model_state())))
        return state

    def _set_fmu_state(self: Any, state: dict[str, Any]) -> None:
        def restore() -> None:
            for k, a in state["flat"].items():
                self._flat[k][...] = a
            for k, a in state["v"].items():
                self.v[k][...] = a
            self._state_block[...] = state["block"]
            self._flags[RESTORES] += 1  # drops every Volatile cache
            self._configured = state["configured"]
            if self._configured:
                self.restore_model_state(_copied(state["model"]))
            self._outputs_dirty = state["dirty"]
            self._state_outputs_stale = state["state_stale"]

        self._guarded("set FMU state", restore)

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        return pickle.loads(state)
