"""Per-patch wear and RCF results of a run: time-series columns and the summary block.

From the recorded WheelRail outputs ``W_<p>[i]`` (the patch's T-gamma, C-34) and
``A_<p>[i]`` (its Hertz area, C-13a), for every wheel (wheelset ``i``, side ``L``/``R``)
and patch (``1`` tread or main, ``2`` flange in two-point contact), the indices of
:mod:`.wear` (model.md §2.6): the columns ``wear.rate_<p>[i]`` [kg/(m.m^2)],
``wear.mass_loss_<p>[i]`` [kg/m] and ``wear.rcf_<p>[i]`` [1 per axle passage] of the
Parquet file, and the summary's ``wear`` block (steady and peak per patch, for the
leading outer wheel and every wheel). Steady and peak are the summary's own
(:mod:`.results`: mean over the last 0.5 s, largest absolute value).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from railcosim.fmus.common.stations import N_WHEELSETS

from .wear import BUILTIN, DEFAULT_SET, CoefficientSet, mass_loss, rcf_damage, wear_rate

PATCHES = {"tread": "1", "flange": "2"}
SIDES = ("L", "R")
#: derived column -> (unit, description); ``{p}`` the patch (L1 ...), filled per column
COLUMN_KINDS: Mapping[str, tuple[str, str]] = {
    "rate": ("kg/(m.m2)", "USFD wear rate of the {what} (model.md W-1, W-2; 1 ug/(m.mm2) "
                          "= 1e-3 kg/(m.m2))"),
    "mass_loss": ("kg/m", "wheel mass worn per metre rolled at the {what}: wear rate x area "
                          "(W-4)"),
    "rcf": ("1", "WLRM RCF damage per axle passage at the {what} (W-3)"),
}
_WHAT = {"1": "tread (main) patch", "2": "flange patch"}


def scenario_coefficients(scenario: Any) -> CoefficientSet:
    """The scenario's coefficient set (``[wear] coefficients``), the default without one."""
    cs = getattr(scenario, "wear", None)
    return cs if isinstance(cs, CoefficientSet) else BUILTIN[DEFAULT_SET]


def _patch_inputs(columns: Mapping[str, Any], name: str) -> tuple[np.ndarray, np.ndarray] | None:
    w, a = f"wheelrail.W_{name}", f"wheelrail.A_{name}"
    if w not in columns or a not in columns:
        return None
    return np.asarray(columns[w], dtype=float), np.asarray(columns[a], dtype=float)


def wear_columns(columns: Mapping[str, Any], cs: CoefficientSet
                 ) -> dict[str, tuple[np.ndarray, str, str]]:
    """``wear.<kind>_<s><p>[i]`` -> (values, unit, description) for every patch whose
    T-gamma and area columns were recorded (none when the FMU has no area outputs)."""
    out: dict[str, tuple[np.ndarray, str, str]] = {}
    for i in range(1, N_WHEELSETS + 1):
        for s in SIDES:
            for p in PATCHES.values():
                got = _patch_inputs(columns, f"{s}{p}[{i}]")
                if got is None:
                    continue
                tg, area = got
                values = {"rate": wear_rate(tg, area, cs.wear),
                          "mass_loss": mass_loss(tg, area, cs.wear),
                          "rcf": np.where(area > 0.0, rcf_damage(tg, cs.rcf), 0.0)}
                side = "left" if s == "L" else "right"
                for kind, (unit, desc) in COLUMN_KINDS.items():
                    out[f"wear.{kind}_{s}{p}[{i}]"] = (
                        values[kind], unit,
                        desc.format(what=f"{side} {_WHAT[p]} of wheelset {i}"))
    return out


def _patch_summary(cols: Mapping[str, tuple[np.ndarray, str, str]], tg: np.ndarray,
                   s: str, p: str, i: int,
                   steady: Callable[[np.ndarray], float | None],
                   peak: Callable[[np.ndarray], float | None]) -> dict:
    rate = cols[f"wear.rate_{s}{p}[{i}]"][0]
    loss = cols[f"wear.mass_loss_{s}{p}[{i}]"][0]
    rcf = cols[f"wear.rcf_{s}{p}[{i}]"][0]
    return {
        "t_gamma_steady_N": steady(tg), "t_gamma_peak_N": peak(tg),
        "wear_rate_steady_kg_per_m_m2": steady(rate), "wear_rate_peak_kg_per_m_m2": peak(rate),
        "mass_loss_steady_kg_per_m": steady(loss), "mass_loss_peak_kg_per_m": peak(loss),
        "rcf_damage_steady": steady(rcf), "rcf_damage_peak": peak(rcf),
    }


def wear_summary(columns: Mapping[str, Any], cs: CoefficientSet, outer: str,
                 steady: Callable[[np.ndarray], float | None],
                 peak: Callable[[np.ndarray], float | None]) -> dict | None:
    """The summary's ``wear`` block, or None without the area columns (module docstring).

    ``outer``: the outer side ('L'/'R'); ``steady``/``peak``: the summary's reductions.
    """
    cols = wear_columns(columns, cs)
    if not cols:
        return None
    wheels = []
    for i in range(1, N_WHEELSETS + 1):
        for s in SIDES:
            entry: dict[str, Any] = {"wheelset": i, "side": s}
            for patch, p in PATCHES.items():
                got = _patch_inputs(columns, f"{s}{p}[{i}]")
                entry[patch] = (None if got is None else
                                _patch_summary(cols, got[0], s, p, i, steady, peak))
            wheels.append(entry)
    lead = next(w for w in wheels if w["wheelset"] == 1 and w["side"] == outer)
    return {
        "coefficient_set": cs.name, "material": cs.material, "source": cs.source,
        "units": {"t_gamma": "N", "wear_rate": "kg/(m.m2)", "mass_loss": "kg/m",
                  "rcf_damage": "1 (damage per axle passage)"},
        "leading_outer_wheel": lead,
        "wheels": wheels,
    }
