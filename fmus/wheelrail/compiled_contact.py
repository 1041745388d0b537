"""The compiled contact seen from Python: ``evaluate_contact``'s interface over the kernel.

:class:`CompiledContact` holds a :class:`KernelTable` (the arrays of a run-time
table the kernel reads) and the output array of :func:`contact_kernels.contact_kernel`;
it evaluates a kinematics array (:func:`kinematics_array`, rows ``KIN_FIELDS``),
names a rejected input as the numpy path does, returns a :class:`ContactResult` of
views, and gives the rows of the FMU's outputs (:func:`output_source`). The
kernel and the array layout are ``contact_kernels``'s (model.md §2.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contact_kernels import KIN_FIELDS, N_OUT, OUT_ROW, PATCH_QUANTITIES, contact_kernel
from .contact_procedure import PATCHES, ContactResult, Kinematics
from .geometry_table import RuntimeTable
from .normal_problem import ContactParams


@dataclass(frozen=True)
class KernelTable:
    """The arrays of a :class:`RuntimeTable` the kernel reads (C-9 power form, onsets)."""

    y: np.ndarray          # (m,) excursion nodes [m]
    coef: np.ndarray       # (m-1, side, field, 4) Hermite cubic per interval
    on_tread: np.ndarray   # (field, side) tread point at the two-point onset
    on_flange: np.ndarray  # (field, side) flange point at the onset
    has_onset: np.ndarray  # (side,) bool
    yfc: np.ndarray        # (side,) onset excursion, +inf / -inf without one
    yfc0: np.ndarray       # (side,) onset excursion, 0 without one

    @classmethod
    def of(cls, table: RuntimeTable) -> KernelTable:
        def arr(a: np.ndarray) -> np.ndarray:
            return np.ascontiguousarray(a, dtype=float)

        return cls(y=arr(table.y), coef=arr(table.coef), on_tread=arr(table.on_tread),
                   on_flange=arr(table.on_flange), has_onset=table.has_onset.copy(),
                   yfc=arr(table.yfc), yfc0=arr(table.yfc0))


#: FMU output names of the per-patch quantities that differ from the result's
_FMU_QUANTITY = {"xi_y": "xi_t", "W": "work", "A": "area"}


def output_source(name: str) -> tuple[str, str | None]:
    """The :class:`ContactResult` quantity and patch (None: per wheelset) of the FMU
    output ``name`` (``N_L1`` -> ``("N", "L1")``, ``xi_y_R2`` -> ``("xi_t", "R2")``,
    ``Fy_ws`` -> ``("Fy_ws", None)``, ``dFy_dvy_ws`` -> ``("dFy_dvy", None)``)."""
    base, _, patch = name.rpartition("_")
    if patch in PATCHES:
        return _FMU_QUANTITY.get(base, base), patch
    if name.endswith("_ws") and name not in OUT_ROW and name[:-3] in OUT_ROW:
        return name[:-3], None
    return name, None


def kinematics_array(kin: Kinematics, n: int) -> np.ndarray:
    """The ``(len(KIN_FIELDS), n)`` array of ``kin`` (scalars broadcast)."""
    out = np.empty((len(KIN_FIELDS), n))
    for k, name in enumerate(KIN_FIELDS):
        out[k] = getattr(kin, name)
    return out


class CompiledContact:
    """:func:`~.contact_procedure.evaluate_contact` through :func:`contact_kernel`."""

    def __init__(self, table: RuntimeTable, params: ContactParams, n: int) -> None:
        self.table = KernelTable.of(table)
        self.params = params
        self.n = n
        self.out = np.empty((N_OUT, n))
        self.modes = np.empty(n, dtype=np.int64)
        self.derail = np.empty(n, dtype=np.int64)
        self.oor = np.empty(n, dtype=np.bool_)

    def evaluate_array(self, kin_arr: np.ndarray, modes_prev: np.ndarray) -> int:
        """Evaluate into ``self.out``/``modes``/``derail``/``oor``; returns the iterations.

        Raises ``ContactInputError`` (naming variable and value) for inputs the
        numpy path would reject.
        """
        t, p = self.table, self.params
        args = (t.y, t.coef, t.on_tread, t.on_flange, t.has_onset, t.yfc, t.yfc0, float(p.mu),
                p.law_index, int(p.max_iter), float(p.tol), kin_arr)
        out = (np.asarray(modes_prev, dtype=np.int64), self.out, self.modes, self.derail,
               self.oor)
        iterations = contact_kernel(*args, False, *out)
        if iterations < 0:  # an input the fast test rejects: named, else evaluated after all
            Kinematics(**{f: kin_arr[k] for k, f in enumerate(KIN_FIELDS)}).check()
            iterations = contact_kernel(*args, True, *out)
        return int(iterations)

    def result(self, iterations: int) -> ContactResult:
        """A :class:`ContactResult` of views of the last evaluation."""
        o = self.out

        def per_patch(q: str) -> dict:
            b = 4 * PATCH_QUANTITIES.index(q)
            return {p: o[b + j] for j, p in enumerate(PATCHES)}

        rows = {name: o[i] for name, i in OUT_ROW.items()}
        return ContactResult(
            Fy_ws=rows["Fy_ws"], Mz_ws=rows["Mz_ws"], Tspin_ws=rows["Tspin_ws"],
            F_rail_L=rows["F_rail_L"], F_rail_R=rows["F_rail_R"],
            N=per_patch("N"), Fx=per_patch("Fx"), Ft=per_patch("Ft"), Mn=per_patch("Mn"),
            xi_x=per_patch("xi_x"), xi_t=per_patch("xi_t"), phi=per_patch("phi"),
            work=per_patch("work"), area=per_patch("area"),
            Y_L=rows["Y_L"], Y_R=rows["Y_R"], LV_L=rows["LV_L"],
            LV_R=rows["LV_R"], nadal_L=rows["nadal_L"], nadal_R=rows["nadal_R"],
            delta_L=rows["delta_L"], delta_R=rows["delta_R"], r_L=rows["r_L"],
            r_R=rows["r_R"], modes=self.modes, derail=self.derail, out_of_range=self.oor,
            iterations=iterations,
            entry_margin=np.array([rows["entry_margin_L"], rows["entry_margin_R"]]),
            two_point_margin=rows["two_point_margin"], dFy_dvy=rows["dFy_dvy"],
            dFy_dy=rows["dFy_dy"], dMz_ddpsi=rows["dMz_ddpsi"],
            dTspin_domega=rows["dTspin_domega"])

    def output_rows(self, names: tuple[str, ...]) -> np.ndarray:
        """Rows of ``out`` holding the FMU outputs ``names`` (``N_L1``, ``xi_y_R2``,
        ``W_L``, ``Fy_ws`` ...): ``out[rows].ravel()`` is their concatenation."""
        rows = []
        for name in names:
            quantity, patch = output_source(name)
            rows.append(4 * PATCH_QUANTITIES.index(quantity) + PATCHES.index(patch) if patch
                        else OUT_ROW[quantity])
        return np.array(rows, dtype=np.int64)

    def evaluate(self, kin: Kinematics, modes_prev: np.ndarray) -> ContactResult:
        """Same arguments and result as ``evaluate_contact(table, params, kin, modes_prev)``."""
        it = self.evaluate_array(kinematics_array(kin, self.n), modes_prev)
        return self.result(it)
