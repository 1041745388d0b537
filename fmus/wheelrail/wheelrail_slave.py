"""WheelRail.fmu slave: maps FMI variables to :func:`evaluate_contact` (model.md §2).

No continuous state. Discrete state: the committed contact mode of each
wheelset (hysteresis of the two-point logic) and the out-of-range flags used to
log a warning once per excursion. ``step(t, h)`` commits the modes evaluated
from the inputs currently set; outputs at any instant are evaluated from the
current inputs and the committed modes (direct feedthrough).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pythonfmu.enums import Fmi2Status

from ..common import jit
from ..common.slave_base import FmuInputError, ModelSlave
from .wheelrail_interface import N_WHEELSETS, VARIABLES
from .wheelrail_kernels import KIN_FIELDS, CompiledContact
from .wheelrail_normal import (
    CREEP_LAWS,
    PATCHES,
    ContactInputError,
    ContactParams,
    Kinematics,
    evaluate_contact,
)
from .wheelrail_table import DATA_DIR, Materials, RuntimeTable, TableError, load_table


class WheelRailSlave(ModelSlave):
    """Contact forces of N_WHEELSETS wheelsets from a profile geometry table."""

    VARIABLES = VARIABLES
    description = "railcosim wheel/rail contact: geometry table, Kalker, two-point logic"
    _REAL_OUTPUTS = tuple(var.name for var in VARIABLES
                          if var.causality == "output" and var.type == "Real")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        # the Real outputs are one contiguous block of the flat array (table order)
        slices = [self._flat_slice[n] for n in self._REAL_OUTPUTS]
        if any(a.stop != b.start for a, b in zip(slices[:-1], slices[1:], strict=True)):
            raise RuntimeError("WheelRail: the Real outputs are not contiguous in the table")
        self._real_out_block = slice(slices[0].start, slices[-1].stop)
        # flat positions of the kinematics rows, in Kinematics field order (KIN_FIELDS)
        fmu_name = {"y": "y_ws", "vy": "vy_ws", "psi": "psi_ws", "dpsi": "dpsi_ws",
                    "omega": "omega_ws", "kappa": "kappa_ws"}
        idx = np.empty((len(KIN_FIELDS), N_WHEELSETS), dtype=np.int64)
        for k, f in enumerate(KIN_FIELDS):
            sl = self._flat_slice[fmu_name.get(f, f)]
            idx[k] = np.arange(sl.start, sl.stop) if sl.stop - sl.start > 1 else sl.start
        self._kin_idx = idx
        self._compiled: CompiledContact | None = None

    def configure(self) -> None:
        v = self.v
        if int(v["n_wheelsets"]) != N_WHEELSETS:
            raise FmuInputError(f"n_wheelsets = {int(v['n_wheelsets'])}; allowed: "
                                f"{N_WHEELSETS} (structural size of this build)")
        mu = float(v["mu"])
        if not 0.0 < mu <= 1.0:
            raise FmuInputError(f"mu = {mu!r}; allowed (0, 1]")
        young, nu, shear = float(v["young"]), float(v["poisson"]), float(v["shear"])
        for name, val, ok in (("young", young, young > 0), ("shear", shear, shear > 0),
                              ("poisson", nu, 0.0 <= nu <= 0.5)):
            if not ok:
                raise FmuInputError(f"{name} = {val!r}; allowed "
                                    + ("[0, 0.5]" if name == "poisson" else "> 0"))
        # The data of *this* instance's resources: FMUs loaded in one process share the
        # module (sys.modules), whose __file__ may point to another instance's folder.
        data_dir = DATA_DIR
        if getattr(self, "resources", None):
            cand = Path(self.resources).joinpath(*__package__.split("."), "data")
            if cand.is_dir():
                data_dir = cand
        try:
            table = load_table(str(v["profile_pair"].item()), str(v["table_file"].item()),
                               data_dir)
            self.table = RuntimeTable.from_table(table, Materials(young, nu, shear))
        except (TableError, ValueError) as exc:
            raise FmuInputError(str(exc)) from exc
        law = str(v["creep_law"].item())
        if law not in CREEP_LAWS:
            raise FmuInputError(f"creep_law = {law!r}; allowed: {', '.join(CREEP_LAWS)}")
        self.params = ContactParams(mu=mu, creep_law=law)
        # the compiled kernel (wheelrail_kernels.py) when numba is available (common/jit.py)
        self._compiled = None
        if jit.enabled():
            self._compiled = CompiledContact(self.table, self.params, N_WHEELSETS)
            self._out_rows = self._compiled.output_rows(self._REAL_OUTPUTS)
        self.log(f"{self.instance_name}: contact evaluation: "
                 + ("compiled kernel (numba)" if self._compiled is not None else
                    "numpy (numba not importable or RAILCOSIM_JIT=0)"))
        self.modes = np.zeros(N_WHEELSETS, dtype=np.int64)
        self.oor = np.zeros(N_WHEELSETS, dtype=bool)
        self._last = None

    def _kinematics_array(self) -> np.ndarray:
        """The inputs as the ``(KIN_FIELDS, wheelset)`` array (the scalar V broadcast)."""
        return self._flat["Real"][self._kin_idx]

    def _kinematics(self) -> Kinematics:
        arr = self._kinematics_array()
        return Kinematics(**{f: arr[k] for k, f in enumerate(KIN_FIELDS)})

    def _evaluate(self):
        try:
            return evaluate_contact(self.table, self.params, self._kinematics(), self.modes)
        except ContactInputError as exc:
            raise FmuInputError(str(exc)) from exc

    def _evaluate_compiled(self) -> CompiledContact:
        """The compiled evaluation (same results as :meth:`_evaluate`) into its buffers."""
        cc = self._compiled
        try:
            cc.evaluate_array(self._kinematics_array(), self.modes)
        except ContactInputError as exc:
            raise FmuInputError(str(exc)) from exc
        return cc

    def step(self, t: float, h: float) -> None:
        if self._last is not None and not self._outputs_dirty:
            modes, oor = self._last  # outputs already evaluated for these inputs
        elif self._compiled is not None:
            cc = self._evaluate_compiled()
            modes, oor = cc.modes, cc.oor
        else:
            res = self._evaluate()
            modes, oor = res.modes, res.out_of_range
        self.modes = modes.copy()
        self.oor = oor.copy()
        self._last = None

    def _real_outputs(self, res: Any) -> list[np.ndarray]:
        """The Real output rows of ``res`` in variable-table order (C-30 ... C-36)."""
        rows = {name: getattr(res, name) for name in (
            "Fy_ws", "Mz_ws", "Tspin_ws", "F_rail_L", "F_rail_R", "Y_L", "Y_R", "LV_L", "LV_R",
            "nadal_L", "nadal_R", "delta_L", "delta_R", "r_L", "r_R")}
        for name in ("dFy_dvy", "dFy_dy", "dMz_ddpsi", "dTspin_domega"):
            rows[f"{name}_ws"] = getattr(res, name)
        for p in PATCHES:
            rows[f"N_{p}"], rows[f"xi_x_{p}"] = res.N[p], res.xi_x[p]
            rows[f"xi_y_{p}"], rows[f"phi_{p}"] = res.xi_t[p], res.phi[p]
            rows[f"W_{p}"] = res.work[p]
        rows["W_L"] = res.work["L1"] + res.work["L2"]
        rows["W_R"] = res.work["R1"] + res.work["R2"]
        return [rows[name] for name in self._REAL_OUTPUTS]

    def update_outputs(self) -> None:
        # the Real outputs are one contiguous block of the flat array: one assignment
        if self._compiled is not None:
            res = self._evaluate_compiled()
            self._flat["Real"][self._real_out_block] = res.out[self._out_rows].ravel()
            oor = res.oor
        else:
            res = self._evaluate()
            self._flat["Real"][self._real_out_block] = np.concatenate(self._real_outputs(res))
            oor = res.out_of_range
        v = self.v
        v["mode"][...] = res.modes
        v["derail"][...] = res.derail
        self._last = (res.modes.copy(), oor.copy())
        new = oor & ~self.oor
        if np.any(new):
            lo, hi = self.table.y_range
            k = int(np.nonzero(new)[0][0])
            self.log(f"{self.instance_name}: wheelset {k + 1}: excursion y_ws - y_rail outside "
                     f"the contact table [{lo:.4g}, {hi:.4g}] m (flange climbing or lost "
                     "contact); evaluated at the table edge, derail = 2", Fmi2Status.warning)
            self.oor = self.oor | new

    def model_state(self) -> dict[str, Any]:
        return {"modes": self.modes.copy(), "oor": self.oor.copy()}

    def restore_model_state(self, state: dict[str, Any]) -> None:
        self.modes = np.array(state["modes"], dtype=np.int64)
        self.oor = np.array(state["oor"], dtype=bool)
        self._last = None
