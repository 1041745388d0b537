"""TrackIrregular.fmu slave: Track.fmu plus lateral alignment and gauge irregularities.

Everything of the smooth track (layout geometry, rail properties, parameters,
errors) is inherited from :class:`~.slave.TrackSlave`; this class adds the
unstrained rail positions of model.md §1.3 under each wheelset, which the
contact FMU adds to its elastic rail displacements:

    y_rail = y_el + y_irr(s_ws)                                     (T-14)
    v_rail = ẏ_el + (d y_irr/ds)(s_ws) · ṡ                          (T-15)

``ṡ`` (the wheelsets' along-track speed) is the backward difference of the
station positions between the two most recent ``do_step`` calls,
``(s(t) − s(t_prev)) / (t − t_prev)``; it is 0 until the second step (the run-in,
T-13, keeps ``d y_irr/ds = 0`` there) and lags the true speed by about one
step, an error of order ``h · dV/dt · d y_irr/ds``. It is part of the FMU state.
No speed input is needed, so the FMU is a drop-in replacement for Track.fmu.
"""

from __future__ import annotations

import numpy as np

from ..common.slave_base import FmuInputError, StateArray
from ..common.stations import N_WHEELSETS
from .irregular_interface import VARIABLES
from .irregularity import (
    Irregularity,
    IrregularityError,
    RunIn,
    csv_irregularity,
    psd_irregularity,
    resolve_csv_path,
)
from .kernels import irregularity_call
from .slave import TrackSlave


def irregularity_from_values(v: dict[str, np.ndarray], resources: str | None) -> Irregularity:
    """Build the irregularity from the FMU parameters (raises IrregularityError)."""
    source = str(v["irregularity_source"].item())
    origin = str(v["run_in_origin"].item())
    if origin not in ("spiral", "track"):
        raise IrregularityError(f"run_in_origin = {origin!r}; allowed: 'spiral' or 'track'")
    length = float(v["run_in_length"])
    if not (np.isfinite(length) and length >= 0.0):
        raise IrregularityError(f"run_in_length = {length!r} m; allowed: finite and >= 0")
    offset = float(v["tangent_length"]) if origin == "spiral" else 0.0
    run_in = RunIn(offset + length, float(v["fade_length"]))
    scale = float(v["irregularity_scale"])
    if source == "psd":
        return psd_irregularity(
            int(v["track_class"]), int(v["seed"]),
            wavelength_min=float(v["wavelength_min"]),
            wavelength_max=float(v["wavelength_max"]),
            n_components=int(v["n_components"]),
            gauge_scale=float(v["gauge_scale"]), run_in=run_in, scale=scale,
        )
    if source == "csv":
        path = resolve_csv_path(str(v["csv_file"].item()), resources)
        return csv_irregularity(path, max_gap=float(v["csv_max_gap"]), run_in=run_in,
                                scale=scale)
    raise IrregularityError(
        f"irregularity_source = {source!r}; allowed: 'psd' or 'csv'"
    )


#: the irregularity outputs, one contiguous block of the flat array in this order
IRREGULAR_OUTPUTS = ("y_irr_L", "y_irr_R", "v_irr_L", "v_irr_R")


class TrackIrregularSlave(TrackSlave):
    """The smooth track's slave with irregular rails (model.md §1.3)."""

    VARIABLES = VARIABLES
    description = ("railcosim track with lateral alignment and gauge irregularities "
                   "(FRA PSD or measured CSV)")

    # the model state (FMU state, slave_memory.py): the stations and time of the last
    # step (None before the first) and the along-track speed from them
    s_prev = StateArray((N_WHEELSETS,), optional=True)
    t_prev = StateArray()
    s_dot = StateArray((N_WHEELSETS,))

    def configure(self) -> None:
        super().configure()
        try:
            self.irregularity = irregularity_from_values(self.v, self.resources)
        except IrregularityError as exc:
            raise FmuInputError(str(exc)) from exc
        self.s_prev: np.ndarray | None = None  # wheelset stations at the previous step
        self.t_prev = 0.0
        self.s_dot = np.zeros(N_WHEELSETS)
        self._irr_cache = None
        # the compiled kernel and its arguments (kernels.irregularity_call), with the
        # outputs y_irr_L, y_irr_R, v_irr_L, v_irr_R as one view of the flat array
        self._irr_call = irregularity_call(self.irregularity) if self._compiled else None
        rows = [self._flat_slice[n] for n in IRREGULAR_OUTPUTS]
        if any(a.stop != b.start for a, b in zip(rows[:-1], rows[1:], strict=True)):
            raise RuntimeError("TrackIrregular: the outputs are not contiguous in the table")
        self._irr_out = self._flat["Real"][rows[0].start:rows[-1].stop]

    def step(self, t: float, h: float) -> None:
        super().step(t, h)
        s = self.v["s_station"][:N_WHEELSETS].copy()
        if self.s_prev is not None and t > self.t_prev:
            self.s_dot = (s - self.s_prev) / (t - self.t_prev)
        self.s_prev, self.t_prev = s, t

    def update_outputs(self) -> None:
        super().update_outputs()
        if self._irr_call is not None:  # one call: the kernel writes the four outputs
            kernel, args = self._irr_call
            kernel(self._s, self.s_dot, *args, self._irr_out)
            return
        v = self.v
        s = v["s_station"][:N_WHEELSETS]
        # a pure function of s: reuse it while s does not change
        cached = getattr(self, "_irr_cache", None)
        if cached is None or not np.array_equal(cached[0], s):
            cached = (s.copy(), self.irregularity(s))
            self._irr_cache = cached
        y_l, y_r, d_l, d_r = cached[1]
        v["y_irr_L"][...], v["y_irr_R"][...] = y_l, y_r
        v["v_irr_L"][...], v["v_irr_R"][...] = d_l * self.s_dot, d_r * self.s_dot
