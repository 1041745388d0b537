"""WheelRail.fmu slave: maps FMI variables to :func:`evaluate_contact` (model.md §2).

Continuous state: the elastic lateral displacements of the eight massless rails
(model.md §1.2), integrated over each step with the force of the step's start
held (T-8). At every evaluation the rail velocities solve ``c v + k y = F(v)``
together with the contact (T-17, :func:`~.rails.solve_rails`),
so the rail-velocity loop closes inside this FMU (model.md §4.1). Discrete
state: the committed contact mode of each wheelset (hysteresis of the two-point
logic) and the out-of-range flags used to log a warning once per excursion.
``step(t, h)`` commits the modes evaluated from the inputs currently set and
advances the rails; outputs at any instant are evaluated from the current
inputs, the rail state and the committed modes (direct feedthrough).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pythonfmu.enums import Fmi2Status

from ..common import jit
from ..common.slave_base import FmuInputError, ModelSlave, StateArray, Volatile
from . import rail_kernels
from .compiled_contact import CompiledContact, output_source
from .contact_kernels import KIN_FIELDS
from .contact_procedure import ContactInputError, Kinematics, evaluate_contact
from .geometry_table import DATA_DIR
from .interface import N_WHEELSETS, VARIABLES
from .parameters import contact_from_values
from .rails import (
    RailSolution,
    rail_decay,
    rail_step,
    rail_velocity,
    solve_rails,
)

#: the outputs that are the rails' state and velocity, not a contact result
RAIL_OUTPUTS = ("y_rail_L", "y_rail_R", "v_rail_L", "v_rail_R")
#: tolerance of the rail-velocity solve [m/s] (T-17): a creep-force error below 0.1 N,
#: the reference solver's (model.md §1.2)
RAIL_ATOL = 1.0e-7
#: most Newton-secant corrections of one rail-velocity solve (T-17)
RAIL_MAX_ITERATIONS = 30
#: the inputs echoed as the linearisation point of the contact outputs (V-19)
EVAL_ECHO = ("y_ws", "vy_ws", "dpsi_ws", "omega_ws")
#: ``_last`` after a compiled evaluation: its result is in the compiled arrays
_COMPILED = "compiled"


class WheelRailSlave(ModelSlave):
    """Contact forces of N_WHEELSETS wheelsets from a profile geometry table, with the
    2*N_WHEELSETS massless rails under the wheels."""

    VARIABLES = VARIABLES
    description = ("railcosim wheel/rail contact: geometry table, Kalker, two-point logic, "
                   "massless flexible rails")
    _REAL_OUTPUTS = tuple(var.name for var in VARIABLES if var.causality == "output"
                          and var.type == "Real" and var.name not in RAIL_OUTPUTS
                          and not var.name.endswith("_eval"))

    # the model state (FMU state, slave_memory.py), described in __init__
    modes = StateArray((N_WHEELSETS,), np.int64)
    oor = StateArray((N_WHEELSETS,), np.bool_)
    y_el = StateArray((2 * N_WHEELSETS,))
    v_guess = StateArray((2 * N_WHEELSETS,))
    slope_guess = StateArray((2 * N_WHEELSETS,))
    v_hist = StateArray((2, 2 * N_WHEELSETS))
    t_hist = StateArray((2,))
    #: the evaluation at the current inputs (update_outputs), reused by step; a restore
    #: drops it
    _last = Volatile()

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        # the contact's Real outputs are one contiguous block of the flat array
        slices = [self._flat_slice[n] for n in self._REAL_OUTPUTS]
        if any(a.stop != b.start for a, b in zip(slices[:-1], slices[1:], strict=True)):
            raise RuntimeError("WheelRail: the contact outputs are not contiguous in the table")
        self._real_out_block = slice(slices[0].start, slices[-1].stop)
        # flat positions of the kinematics rows, in Kinematics field order (KIN_FIELDS);
        # the rail rows are this FMU's own outputs, written before each evaluation
        fmu_name = {"y": "y_ws", "vy": "vy_ws", "psi": "psi_ws", "dpsi": "dpsi_ws",
                    "omega": "omega_ws", "kappa": "kappa_ws"}
        idx = np.empty((len(KIN_FIELDS), N_WHEELSETS), dtype=np.int64)
        for k, f in enumerate(KIN_FIELDS):
            sl = self._flat_slice[fmu_name.get(f, f)]
            idx[k] = np.arange(sl.start, sl.stop) if sl.stop - sl.start > 1 else sl.start
        self._kin_idx = idx
        # the first flat position of each block the compiled glue writes or reads
        # (rail_kernels.P_*), each block checked contiguous in the table's order
        self._glue_pos = np.array([self._block_start(names, kind) for names, kind in (
            (RAIL_OUTPUTS, "Real"), (("y_irr_L", "y_irr_R", "v_irr_L", "v_irr_R"), "Real"),
            (("k_rail_L", "k_rail_R", "c_rail_L", "c_rail_R"), "Real"),
            (self._REAL_OUTPUTS, "Real"), (tuple(f"{n}_eval" for n in EVAL_ECHO), "Real"),
            (("mode",), "Integer"), (("derail",), "Integer"))], dtype=np.int64)
        self._echo_src = np.concatenate([np.arange(self._flat_slice[n].start,
                                                   self._flat_slice[n].stop)
                                         for n in EVAL_ECHO])
        self._kin_work = np.empty((len(KIN_FIELDS), N_WHEELSETS))
        self._rail_work = np.zeros((3, 2 * N_WHEELSETS))  # rail_kernels.W_* rows
        self._compiled: CompiledContact | None = None
        #: with the compiled contact, also the glue around it compiled (rail_kernels); False:
        #: the Python glue (the numpy path's), which the differential tests compare with
        self.compiled_glue = True
        n = 2 * N_WHEELSETS
        self.y_el = np.zeros(n)  # elastic rail displacements [L1..L4, R1..R4] (T-7)
        self.v_guess = np.zeros(n)  # first guess of the next rail-velocity solve (T-17)
        self.slope_guess = np.zeros(n)  # its Newton slopes dF/dv
        self.v_hist = np.zeros((2, n))  # the last two solutions at the start of a step ...
        self.t_hist = np.full(2, np.nan)  # ... and their times (nan: none yet)
        # the compiled glue's rail decay factors, formed by numpy (rails.rail_decay)
        # and kept while the step size and the rails' k and c are those of decay_key
        p_kc = int(self._glue_pos[rail_kernels.P_KC])
        self._rail_kc = self._flat["Real"][p_kc:p_kc + 2 * n]  # a view: [k..., c...]
        self._rail_decay = np.empty(n)
        self._decay_key = np.full(1 + 2 * n, np.nan)  # [h, k..., c...]; nan: none yet
        self.rail_iterations = 0  # Newton-secant corrections made (statistics only)
        self._rail_warned = False

    def _block_start(self, names: tuple[str, ...], kind: str) -> int:
        """The flat position of the first of ``names``, checked to be one contiguous
        block of the ``kind`` array in this order."""
        rows = [self._flat_slice[n] for n in names]
        if any(a.stop != b.start for a, b in zip(rows[:-1], rows[1:], strict=True)) or (
                self._flat[kind].size < rows[-1].stop):
            raise RuntimeError(f"WheelRail: {', '.join(names)} are not contiguous in the table")
        return rows[0].start

    def configure(self) -> None:
        v = self.v
        # The data of *this* instance's resources: FMUs loaded in one process share the
        # module (sys.modules), whose __file__ may point to another instance's folder.
        data_dir = DATA_DIR
        if getattr(self, "resources", None):
            cand = Path(self.resources).joinpath(*__package__.split("."), "data")
            if cand.is_dir():
                data_dir = cand
        try:
            model = contact_from_values(v, data_dir)
        except ValueError as exc:  # a refused parameter or a table that cannot be read
            raise FmuInputError(str(exc)) from exc
        self.table, self.params = model.table, model.params
        # the compiled kernel (contact_kernels.py) when numba is available (common/jit.py)
        self._compiled = None
        if jit.enabled():
            self._compiled = CompiledContact(self.table, self.params, N_WHEELSETS)
            self._out_rows = self._compiled.output_rows(self._REAL_OUTPUTS)
            self._f_rail_rows = self._compiled.output_rows(("F_rail_L", "F_rail_R"))
        self.log(f"{self.instance_name}: contact evaluation: "
                 + ("compiled kernel (numba)" if self._compiled is not None else
                    "numpy (numba not importable or RAILCOSIM_JIT=0)"))
        self.modes = np.zeros(N_WHEELSETS, dtype=np.int64)
        self.oor = np.zeros(N_WHEELSETS, dtype=bool)
        self.y_el[...] = 0.0  # the rails start unstrained, the run centred (model.md §1.2)
        self.v_guess[...] = 0.0
        self.slope_guess[...] = 0.0
        self.v_hist[...] = 0.0
        self.t_hist[...] = np.nan
        self._last = None

    # ------------------------------------------------------------------ evaluation
    def _kinematics_array(self) -> np.ndarray:
        """The inputs as the ``(KIN_FIELDS, wheelset)`` array (the scalar V broadcast)."""
        return self._flat["Real"][self._kin_idx]

    def _kinematics(self) -> Kinematics:
        arr = self._kinematics_array()
        return Kinematics(**{f: arr[k] for k, f in enumerate(KIN_FIELDS)})

    def _rail_properties(self) -> tuple[np.ndarray, np.ndarray]:
        """Stiffness and damping of the eight rails (inputs), checked > 0 (T-7)."""
        v = self.v
        k = np.concatenate((v["k_rail_L"], v["k_rail_R"]))
        c = np.concatenate((v["c_rail_L"], v["c_rail_R"]))
        if not (float(k.min()) > 0.0 and float(c.min()) > 0.0):
            for name, arr in (("k_rail", k), ("c_rail", c)):
                bad = np.flatnonzero(~(arr > 0.0))
                if bad.size:
                    j = int(bad[0])
                    side, ws = "LR"[j // N_WHEELSETS], j % N_WHEELSETS + 1
                    raise FmuInputError(
                        f"{name}_{side}[{ws}] = {float(arr[j])!r}; allowed > 0 (a massless "
                        "rail needs stiffness and damping, model.md T-7)")
        return k, c

    def _contact(self, v_el: np.ndarray) -> tuple[Any, np.ndarray]:
        """The contact with the elastic rail velocities ``v_el`` (the rail positions
        already written); returns the result and the force of each wheel on its rail."""
        v, w = self.v, N_WHEELSETS
        v["v_rail_L"][...] = v_el[:w] + v["v_irr_L"]
        v["v_rail_R"][...] = v_el[w:] + v["v_irr_R"]
        try:
            if self._compiled is not None:
                cc = self._compiled
                cc.evaluate_array(self._kinematics_array(), self.modes)
                return cc, cc.out[self._f_rail_rows].ravel()
            res = evaluate_contact(self.table, self.params, self._kinematics(), self.modes)
        except ContactInputError as exc:
            raise FmuInputError(str(exc)) from exc
        return res, np.concatenate((res.F_rail_L, res.F_rail_R))

    def _solve(self) -> tuple[Any, np.ndarray, np.ndarray, RailSolution, np.ndarray,
                              np.ndarray]:
        """Contact and rails at the current inputs and rail state (T-17): the result, its
        out-of-range flags, the rail forces, the rail-velocity solution and the rails'
        stiffness and damping."""
        v, w = self.v, N_WHEELSETS
        v["y_rail_L"][...] = self.y_el[:w] + v["y_irr_L"]
        v["y_rail_R"][...] = self.y_el[w:] + v["y_irr_R"]
        k, c = self._rail_properties()
        res, f_rail, sol = solve_rails(self._contact, self.y_el, k, c, self.v_guess,
                                       self.slope_guess, atol=RAIL_ATOL,
                                       max_iterations=RAIL_MAX_ITERATIONS)
        self.rail_iterations += sol.iterations
        if not sol.converged:
            self._warn_rails(sol.iterations)
        oor = res.oor if self._compiled is not None else res.out_of_range
        return res, oor, f_rail.copy(), sol, k, c

    def _evaluate_compiled(self, log_excursion: bool) -> bool:
        """Rails, contact and every output in one compiled call (``rail_kernels``);
        False (nothing to keep) when an input is refused: the Python path names it."""
        cc = self._compiled
        assert cc is not None
        t, p = cc.table, cc.params
        status, iterations, new_oor = rail_kernels.evaluate_outputs(
            self._flat["Real"], self._flat["Integer"], self._kin_idx, self._glue_pos,
            self._out_rows, self._echo_src, self.y_el, self.v_guess, self.slope_guess,
            self.modes, self.oor, t.y, t.coef, t.on_tread, t.on_flange, t.has_onset, t.yfc,
            t.yfc0, float(p.mu), p.law_index, int(p.max_iter), float(p.tol), RAIL_ATOL,
            RAIL_MAX_ITERATIONS, self._kin_work, cc.out, cc.modes, cc.derail, cc.oor,
            self._rail_work)
        if status >= rail_kernels.BAD_RAIL:
            return False
        self.rail_iterations += iterations
        if status == rail_kernels.NOT_CONVERGED:
            self._warn_rails(iterations)
        self._last = _COMPILED
        if new_oor and log_excursion:
            self._log_excursion(cc.oor)
        return True

    def _warn_rails(self, iterations: int) -> None:
        if not self._rail_warned:
            self._rail_warned = True
            self.log(f"{self.instance_name}: rail velocities not converged to {RAIL_ATOL:g} m/s in "
                     f"{iterations} iterations (a contact state changing between "
                     "iterates); the last iterate is used", Fmi2Status.warning)

    def _log_excursion(self, oor: np.ndarray) -> None:
        """Warn once per excursion of a wheelset outside the contact table."""
        new = oor & ~self.oor
        if np.any(new):
            lo, hi = self.table.y_range
            k = int(np.nonzero(new)[0][0])
            self.log(f"{self.instance_name}: wheelset {k + 1}: excursion y_ws - y_rail outside "
                     f"the contact table [{lo:.4g}, {hi:.4g}] m (flange climbing or lost "
                     "contact); evaluated at the table edge, derail = 2", Fmi2Status.warning)
            self.oor = self.oor | new

    def step(self, t: float, h: float) -> None:
        cc = self._compiled
        fresh = self._last is _COMPILED and not self._outputs_dirty  # evaluated at these inputs
        if cc is not None and self.compiled_glue and (
                fresh or self._evaluate_compiled(log_excursion=False)):
            args = (self._flat["Real"], self._glue_pos[rail_kernels.P_KC], cc.modes, cc.oor,
                    self._rail_work, t, h, self._rail_decay, self._decay_key)
            rest = (self.modes, self.oor, self.y_el, self.v_hist, self.t_hist,
                    self.v_guess, self.slope_guess)
            # a new h (seen here: no kernel call wasted on it), k or c: decay formed anew
            if h != self._decay_key[0] or not rail_kernels.advance_rails(*args, True, *rest):
                n = self._rail_decay.shape[0]
                rail_decay(self._rail_kc[:n], self._rail_kc[n:], h, out=self._rail_decay)
                self._decay_key[0] = h
                self._decay_key[1:] = self._rail_kc
                rail_kernels.advance_rails(*args, False, *rest)
            self._last = None
            return
        if self._last is not None and not self._outputs_dirty:
            modes, oor, f_rail, sol, k, c = self._last  # evaluated already for these inputs
        else:
            res, oor, f_rail, sol, k, c = self._solve()
            modes = res.modes
        self.modes = modes.copy()
        self.oor = oor.copy()
        # (T-8) the rails over the step with the force of its start held
        self.y_el = rail_step(self.y_el, f_rail, k, c, h)
        # the next solve (at t + h) starts from the last two solutions extrapolated in
        # time, or, before there are two, from the held force's velocity at t + h
        self.v_hist[0], self.v_hist[1] = self.v_hist[1], sol.v
        self.t_hist[0], self.t_hist[1] = self.t_hist[1], t
        t0, t1 = self.t_hist
        if t1 > t0:  # False while either is nan
            self.v_guess = sol.v + (sol.v - self.v_hist[0]) * (h / (t1 - t0))
        else:
            self.v_guess = rail_velocity(self.y_el, f_rail, k, c)
        self.slope_guess = sol.slope.copy()
        self._last = None

    def _real_outputs(self, res: Any) -> list[np.ndarray]:
        """The Real output rows of ``res`` in variable-table order (C-30 ... C-36)."""
        rows = []
        for name in self._REAL_OUTPUTS:
            quantity, patch = output_source(name)
            value = getattr(res, quantity)
            rows.append(value[patch] if patch else value)
        return rows

    def update_outputs(self) -> None:
        if (self._compiled is not None and self.compiled_glue
                and self._evaluate_compiled(log_excursion=True)):
            return
        res, oor, f_rail, sol, k_r, c_r = self._solve()  # also writes the rail outputs
        # the contact outputs are one contiguous block of the flat array: one assignment
        if self._compiled is not None:
            self._flat["Real"][self._real_out_block] = res.out[self._out_rows].ravel()
        else:
            self._flat["Real"][self._real_out_block] = np.concatenate(self._real_outputs(res))
        v = self.v
        for name in EVAL_ECHO:
            v[f"{name}_eval"][...] = v[name]
        v["mode"][...] = res.modes
        v["derail"][...] = res.derail
        self._last = (res.modes.copy(), oor.copy(), f_rail, sol, k_r, c_r)
        self._log_excursion(oor)

