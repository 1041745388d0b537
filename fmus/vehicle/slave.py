"""Vehicle.fmu slave: maps FMI variables to the pure vehicle model (model.md §3).

Parameters are read and validated on exit from initialisation (``configure``); each
``do_step`` integrates the 34 body states over the communication step with the
inputs held (RK4 sub-steps, V-22). All internal state (the state vector and the
model time) is saved by the FMU-state hooks.

With numba (``common/jit.py``) and linear element laws, the step and the element-force
outputs are the compiled kernels of ``kernels.py`` (the same equations; the
numpy functions of ``eom``/``integrator`` otherwise).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..common import jit
from ..common.parameters import ParameterError
from ..common.slave_base import FmuInputError, ModelSlave, StateArray, Volatile
from . import kernels
from .eom import (
    FrameTerms,
    VehicleDivergenceError,
    VehicleInputs,
    check_state,
    initial_state,
    output_array,
    station_positions,
    structure,
    track_frame_terms,
    with_contact_terms,
)
from .integrator import rk4_advance_prepared
from .interface import VARIABLES
from .layout import INPUT_ROWS, N_STATES, OUTPUT_ROWS, STATE, STATE_NAMES
from .parameters import vehicle_from_values
from .terms import spin_derivative

#: the linearisation-point inputs of V-19 and the states they stand for
_EVAL_ROWS = (("y_ws_eval", "y_ws"), ("vy_ws_eval", "vy_ws"), ("dpsi_ws_eval", "dpsi_ws"),
              ("omega_ws_eval", "omega_ws"))


class VehicleSlave(ModelSlave):
    """Carbody, two trucks and four wheelsets (34 states) in track-following frames."""

    VARIABLES = VARIABLES
    description = "railcosim vehicle: carbody, two trucks, four wheelsets with spin"

    #: the inputs the track frame terms depend on (track_frame_terms)
    _GEOMETRY_NAMES = ("kappa", "dkappa_ds", "phi_se", "dphi_se_ds", "axle_torque")

    # the model state (FMU state, slave_memory.py): the body states and the model time
    x = StateArray((N_STATES,))
    t_now = StateArray()
    t_start = StateArray()
    _frame_key = Volatile()  # geometry inputs of _frame_cache; a restore drops it

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._frame_key: bytes | None = None
        self._frame_cache: FrameTerms | None = None
        self.t_start = 0.0
        self.t_now = 0.0
        self.x = np.zeros(N_STATES)
        flat, rows = self._flat["Real"], self._flat_slice
        # every state is the output of its name (STATE_NAMES): their flat positions
        pos = []
        for name in STATE_NAMES:
            row, _, index = name.partition("[")
            pos.append(rows[row].start + (int(index[:-1]) - 1 if index else 0))
        self._state_out_pos = np.array(pos)
        # the compiled kernels take the held inputs as one view of the flat array
        # (layout.INPUT_ROWS); both paths write the element outputs as one
        # array (OUTPUT_ROWS)
        ins = [rows[n] for n, _ in INPUT_ROWS]
        if any(a.stop != b.start for a, b in zip(ins[:-1], ins[1:], strict=True)) or [
                a.stop - a.start for a in ins] != [k for _, k in INPUT_ROWS]:
            raise RuntimeError("Vehicle: the held inputs are not contiguous in the table "
                               "in the order of layout.INPUT_ROWS")
        self._u_flat = flat[ins[0].start:ins[-1].stop]
        self._out_pos = np.concatenate(
            [np.arange(rows[n].start, rows[n].stop) for n, _ in OUTPUT_ROWS])
        self._kernel_out = np.empty(len(self._out_pos))
        # kernels.state_outputs's positions (kernels.POS_*)
        self._state_kernel_pos = np.array([rows["s_station"].start, rows["V"].start,
                                           rows["gamma_s"].start,
                                           rows["gamma_s"].stop - rows["gamma_s"].start])
        self._kernel: tuple[np.ndarray, ...] | None = None  # KernelModel.arrays()
        # (V-19) the linearisation-point inputs and the states they stand for
        self._eval_input_pos = np.concatenate(
            [np.arange(rows[n].start, rows[n].stop) for n, _ in _EVAL_ROWS])
        self._eval_state_pos = np.concatenate(
            [np.arange(N_STATES)[STATE[q]] for _, q in _EVAL_ROWS])
        self._eval_omega = rows["omega_ws_eval"]

    def setup_experiment(self, start_time: float, stop_time: Any = None,
                         tolerance: Any = None) -> None:
        self.t_start = float(start_time)

    # ------------------------------------------------------------------ configure
    def configure(self) -> None:
        try:
            setup = vehicle_from_values(self.v)
        except ParameterError as exc:
            raise FmuInputError(str(exc)) from exc
        self.params = setup.params
        # (V-19b) creep damping of the spin used when the contact gives no derivative
        self.spin_damping_estimate = setup.spin_damping_estimate
        speed, h_sub = setup.speed, setup.h_sub
        self.speed, self.h_sub = speed, h_sub
        self._stations_at_zero = station_positions(self.params, 0.0)  # (V-1), s_lead = 0
        # the compiled kernels (kernels.py) when numba is available and the
        # element laws are linear (the affine form of V-24)
        use_kernel = jit.enabled() and not structure(self.params).hardening
        self._kernel = kernels.KernelModel.of(self.params).arrays() if use_kernel else None
        self.x = initial_state(self.params, speed)
        if self._kernel is not None:
            # compile (or load from numba's cache) now, in initialisation, not in the
            # first step: one throw-away step of the initial state
            kernels.step(self.x.copy(), self.x, h_sub, h_sub, self._u_flat, speed,
                         float(self.v["axle_torque"]), self.spin_damping_estimate,
                         self._kernel)
        self.log(f"{self.instance_name}: vehicle step: "
                 + ("compiled kernel (numba)" if self._kernel is not None else
                    "numpy (numba not importable, RAILCOSIM_JIT=0 or hardening springs)"))
        self._frame_key = None
        self.t_now = self.t_start

    # ------------------------------------------------------------------ model calls
    def _inputs(self) -> VehicleInputs:
        """The held inputs of a step, as views of the variables and of the state (used
        within the call only: the model copies what it keeps, and neither the inputs
        nor ``self.x`` change in place while it runs)."""
        v = self.v
        x_ref = self._linearisation_point()
        return VehicleInputs(
            V=self.speed, T_drive=float(v["axle_torque"]),
            Fy=v["Fy_ws"], Mz=v["Mz_ws"], Tspin=v["Tspin_ws"],
            kappa=v["kappa"], dkappa_ds=v["dkappa_ds"],
            phi_se=v["phi_se"], dphi_se_ds=v["dphi_se_ds"],
            dFy_dvy=v["dFy_dvy_ws"], dMz_ddpsi=v["dMz_ddpsi_ws"],
            dTspin_domega=spin_derivative(v["dTspin_domega_ws"], self.spin_damping_estimate),
            dFy_dy=v["dFy_dy_ws"], vy_ref=x_ref[STATE["vy_ws"]],
            dpsi_ref=x_ref[STATE["dpsi_ws"]], omega_ref=x_ref[STATE["omega_ws"]],
            y_ref=x_ref[STATE["y_ws"]],
        )

    def _linearisation_point(self) -> np.ndarray:
        """The state about which the held contact inputs are expanded (V-19): the
        wheelset state they were evaluated at where the contact gives it (the
        ``*_eval`` inputs; unconnected, ``omega_ws_eval`` keeps its start 0, which no
        running wheelset has), else the step's start state."""
        flat = self._flat["Real"]
        # four floats: Python compares them faster than a numpy reduction would
        given = [w > 0.0 for w in flat[self._eval_omega].tolist()]
        if not any(given):
            return self.x
        x_ref = self.x.copy()
        if all(given):
            x_ref[self._eval_state_pos] = flat[self._eval_input_pos]
        else:
            use = np.tile(given, len(_EVAL_ROWS))
            x_ref[self._eval_state_pos[use]] = flat[self._eval_input_pos[use]]
        return x_ref

    def _track_frame(self, u: VehicleInputs | None = None) -> FrameTerms:
        """Terms of the track geometry inputs, computed once per distinct geometry
        (``u``: the inputs if the caller has them already)."""
        v = self.v
        key = b"".join(v[name].tobytes() for name in self._GEOMETRY_NAMES)
        if key != self._frame_key:
            self._frame_cache = track_frame_terms(u or self._inputs(), self.params)
            self._frame_key = key
        return self._frame_cache

    def _frame(self) -> FrameTerms:
        """All held-input terms of a step: the track part plus the contact part (V-19)."""
        u = self._inputs()
        return with_contact_terms(self._track_frame(u), u)

    def step(self, t: float, h: float) -> None:
        try:
            if self._kernel is not None:
                x, n, k = kernels.step(self.x, self._linearisation_point(), h, self.h_sub,
                                       self._u_flat, self.speed,
                                       float(self.v["axle_torque"]),
                                       self.spin_damping_estimate, self._kernel)
                if k >= 0:  # (V-23) out of bounds after sub-step k: the numpy path's error
                    check_state(t + (k + 1) * (h / n), x)
                self.x = x
            else:
                self.x = rk4_advance_prepared(self.x, t, h, self.h_sub, self._frame(),
                                              self.params)
        except VehicleDivergenceError as exc:
            raise FmuInputError(str(exc)) from exc
        self.t_now = t + h

    def _s_lead(self) -> float:
        """The leading wheelset's along-track position now (V-1) [m]."""
        return float(self.v["s0"]) + self.speed * (self.t_now - self.t_start)

    def update_state_outputs(self) -> None:
        """The outputs of the state and time alone: stations and body motions."""
        if self._kernel is not None:  # one call: kernels.state_outputs
            kernels.state_outputs(self._flat["Real"], self.x, self._state_out_pos,
                                  self._state_kernel_pos, self._stations_at_zero,
                                  self._s_lead(), self.speed)
            return
        v = self.v
        # (V-1) station_positions(p, s_lead) = s_lead + station_positions(p, 0)
        v["s_station"][...] = self._s_lead() + self._stations_at_zero
        v["V"][...] = self.speed
        self._flat["Real"][self._state_out_pos] = self.x
        v["gamma_s"][...] = 0.0

    def update_outputs(self) -> None:
        # the outputs do not depend on the contact inputs (none is direct feedthrough:
        # the wheel loads use the truck accelerations, which the contact does not enter)
        if self._kernel is not None:  # one call: kernels.all_outputs
            kernels.all_outputs(self._flat["Real"], self.x, self._state_out_pos,
                                self._state_kernel_pos, self._stations_at_zero, self._s_lead(),
                                self.speed, self._u_flat, self._kernel, self._kernel_out,
                                self._out_pos)
            return
        self.update_state_outputs()
        self._flat["Real"][self._out_pos] = output_array(self.x, self._track_frame(),
                                                         self.params)

