"""Track.fmu slave: maps FMI variables to the pure track model (model.md §1).

No state: the outputs are the layout's geometry at the stations (T-6) and the
rails' lateral stiffness and damping under each wheel. The massless rails
themselves are integrated by the contact FMU, where their force is computed
(model.md §1.2, §4.1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..common import jit
from ..common.parameters import ParameterError, check
from ..common.slave_base import FmuInputError, ModelSlave, Volatile
from ..common.stations import N_WHEELSETS
from .geometry import (
    GEOMETRY_OUTPUTS,
    TrackParameterError,
    layout_from_values,
    station_geometry,
)
from .interface import VARIABLES
from .kernels import track_outputs
from .parameters import PARAMETERS

#: the outputs of a step, one contiguous block of the flat array in this order
OUTPUT_BLOCK = (*GEOMETRY_OUTPUTS, "k_rail_L", "k_rail_R", "c_rail_L", "c_rail_R")


class TrackSlave(ModelSlave):
    """Track geometry at the stations and the rail properties under the wheels."""

    VARIABLES = VARIABLES
    description = "railcosim track: faired spirals, curve, rail stiffness and damping"

    # no model state; the stations the geometry outputs were computed at, dropped by a
    # restore (which brings back other outputs)
    _geometry_key = Volatile()

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        rows = [self._flat_slice[name] for name in OUTPUT_BLOCK]
        if any(a.stop != b.start for a, b in zip(rows[:-1], rows[1:], strict=True)):
            raise RuntimeError("Track: the outputs are not contiguous in the table in the "
                               "order of slave.OUTPUT_BLOCK")
        flat = self._flat["Real"]
        self._out = flat[rows[0].start:rows[-1].stop]  # views: written in place
        self._s = self.v["s_station"]

    def configure(self) -> None:
        v = self.v
        try:
            check(PARAMETERS, v)
            self.layout = layout_from_values(v)
        except (ParameterError, TrackParameterError) as exc:
            raise FmuInputError(str(exc)) from exc
        self.k = np.full(2 * N_WHEELSETS, float(v["k_rail"]))  # [L1..L4, R1..R4]
        self.c = np.full(2 * N_WHEELSETS, float(v["c_rail"]))
        self._rails = np.concatenate((self.k, self.c))  # the rail outputs, block order
        self._shape = self.layout.shape_parameters
        # the compiled kernel (kernels.py) when numba is available (common/jit.py)
        self._compiled = jit.enabled()
        self._geometry_key: bytes | None = None  # s_station of the geometry outputs

    def step(self, t: float, h: float) -> None:
        """No state to advance: the outputs are functions of the inputs."""

    def update_outputs(self) -> None:
        """The geometry at the stations (T-6) and the rail properties: one kernel call,
        or on the numpy path one vectorised evaluation and one assignment."""
        key = self._s.tobytes()
        if key == self._geometry_key:
            return
        if self._compiled:
            track_outputs(self._s, self._shape, self._rails, self._out)
        else:
            self._out[...] = np.concatenate((*station_geometry(self._s, *self._shape),
                                             self._rails))
        self._geometry_key = key

