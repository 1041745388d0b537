"""Track.fmu slave: maps FMI variables to the pure track model (model.md §1).

No state: the outputs are the layout's geometry at the stations (T-6) and the
rails' lateral stiffness and damping under each wheel. The massless rails
themselves are integrated by the contact FMU, where their force is computed
(model.md §1.2, §4.1).
"""

from __future__ import annotations

import numpy as np

from ..common.parameters import ParameterError, check
from ..common.slave_base import FmuInputError, ModelSlave, Volatile
from .track_geometry import TrackParameterError, layout_from_values
from .track_interface import N_WHEELSETS, VARIABLES
from .track_parameters import PARAMETERS


class TrackSlave(ModelSlave):
    """Track geometry at the stations and the rail properties under the wheels."""

    VARIABLES = VARIABLES
    description = "railcosim track: faired spirals, curve, rail stiffness and damping"

    # no model state; the stations the geometry outputs were computed at, dropped by a
    # restore (which brings back other outputs)
    _geometry_key = Volatile()

    def configure(self) -> None:
        v = self.v
        try:
            check(PARAMETERS, v)
            self.layout = layout_from_values(v)
        except (ParameterError, TrackParameterError) as exc:
            raise FmuInputError(str(exc)) from exc
        self.k = np.full(2 * N_WHEELSETS, float(v["k_rail"]))  # [L1..L4, R1..R4]
        self.c = np.full(2 * N_WHEELSETS, float(v["c_rail"]))
        self._geometry_key: bytes | None = None  # s_station of the geometry outputs

    def step(self, t: float, h: float) -> None:
        """No state to advance: the outputs are functions of the inputs."""

    def update_outputs(self) -> None:
        v = self.v
        key = v["s_station"].tobytes()
        if key != self._geometry_key:
            for name, arr in self.layout.geometry(v["s_station"]).items():
                v[name][...] = arr
            self._geometry_key = key
        w = N_WHEELSETS
        v["k_rail_L"][...], v["k_rail_R"][...] = self.k[:w], self.k[w:]
        v["c_rail_L"][...], v["c_rail_R"][...] = self.c[:w], self.c[w:]
