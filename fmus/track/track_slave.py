"""Track.fmu slave: maps FMI variables to the pure track model (model.md §1).

No state: the outputs are the layout's geometry at the stations (T-6) and the
rails' lateral stiffness and damping under each wheel. The massless rails
themselves are integrated by the contact FMU, where their force is computed
(model.md §1.2, §4.1).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..common.rails import RailParameterError, check_rail
from ..common.slave_base import FmuInputError, ModelSlave
from .track_geometry import TrackLayout, TrackParameterError, radius_from_degrees
from .track_interface import N_STATIONS, N_WHEELSETS, VARIABLES


def layout_from_values(v: dict[str, np.ndarray]) -> TrackLayout:
    """Build the layout from the FMU parameters (exactly one of radius/degrees)."""
    radius, degrees = float(v["curve_radius"]), float(v["curve_degrees"])
    kind = str(v["layout"].item())
    if kind == "curve":
        if (radius > 0.0) == (degrees > 0.0):
            raise TrackParameterError(
                f"curve_radius = {radius!r} m, curve_degrees = {degrees!r}; allowed: "
                "exactly one of them > 0"
            )
        if degrees > 0.0:
            radius = radius_from_degrees(degrees)
    return TrackLayout(
        kind=kind,  # type: ignore[arg-type]
        hand=str(v["hand"].item()),  # type: ignore[arg-type]
        tangent_length=float(v["tangent_length"]),
        spiral_length=float(v["spiral_length"]),
        curve_length=float(v["curve_length"]),
        exit_spiral_length=float(v["exit_spiral_length"]),
        radius=radius if kind == "curve" else 1.0,
        superelevation=float(v["superelevation"]) if kind == "curve" else 0.0,
        contact_spacing=float(v["contact_spacing"]),
        track_length=float(v["track_length"]),
    )


class TrackSlave(ModelSlave):
    """Track geometry at the stations and the rail properties under the wheels."""

    VARIABLES = VARIABLES
    description = "railcosim track: faired spirals, curve, rail stiffness and damping"

    def configure(self) -> None:
        v = self.v
        for name, built in (("n_wheelsets", N_WHEELSETS), ("n_stations", N_STATIONS)):
            if int(v[name]) != built:
                raise FmuInputError(
                    f"{name} = {int(v[name])}; allowed: {built} (structural size of this "
                    "build; rebuild with another size)"
                )
        try:
            self.layout = layout_from_values(v)
            check_rail(float(v["k_rail"]), float(v["c_rail"]))
        except (TrackParameterError, RailParameterError) as exc:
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

    def model_state(self) -> dict[str, Any]:
        return {}

    def restore_model_state(self, state: dict[str, Any]) -> None:
        self._geometry_key = None
