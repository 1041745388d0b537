"""Wear and rolling-contact-fatigue indices of a contact patch from its T-gamma (model.md §2.6).

The one place the two published damage functions are written, for the run summary,
the report, ``sweep`` and a user's script alike (pure numpy, no FMU, no files beyond
a coefficient set)::

    from railcosim.orchestrator.report.wear import BUILTIN, wear_rate, rcf_damage
    rate = wear_rate(t_gamma_N, area_m2, BUILTIN["usfd_r8t"].wear)   # kg/(m.m^2)

* :func:`wear_rate`: the University of Sheffield (USFD) wear function of R8T wheel
  steel against UIC60 900A rail: wear rate [ug/(m.mm^2)] against the wear number per
  unit area T-gamma/A [N/mm^2], three regimes (mild, severe, catastrophic). Inputs and
  result SI: T-gamma [N], area [m^2], rate [kg/(m.m^2)] (1 ug/(m.mm^2) = 1e-3
  kg/(m.m^2)); :func:`usfd_published` is the function in its published units.
* :func:`mass_loss`: wear rate x area, the mass worn from the wheel per metre rolled
  [kg/m].
* :func:`rcf_damage`: the Whole Life Rail Model's RCF damage function for rail
  (Burstow): damage per axle passage against T-gamma [N], zero below the onset,
  rising to a peak, falling to zero where wear removes the cracks it starts.

T-gamma of a patch is its creep force . creepage (the spin term left out, as in the
twin-disc tests behind both functions): WheelRail's per-patch contact work ``W_<p>``
(C-34), the area its ``A_<p>`` (C-13a). A coefficient set (:class:`CoefficientSet`)
holds both functions' numbers; :data:`BUILTIN` names the published ones and
:func:`load_coefficients` reads a set from a TOML file, refusing boundaries out of
order, negative or missing numbers and unknown keys with the file and key named.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

#: 1 ug/(m.mm^2) in kg/(m.m^2); 1 N/mm^2 in N/m^2
UG_PER_M_MM2 = 1.0e-9 / 1.0e-6
N_PER_MM2 = 1.0e6


class CoefficientError(ValueError):
    """A coefficient set that cannot be used; the message names file, key, value."""


@dataclass(frozen=True)
class UsfdCoefficients:
    """The USFD wear function in its published units (model.md §2.6, W-1).

    ``rate = k_mild * x`` for ``x < mild_severe``; ``severe`` (a plateau) up to
    ``severe_catastrophic``; then ``k_catastrophic * x - c_catastrophic``, where
    ``x = T-gamma/A`` [N/mm^2] and rates are [ug/(m.mm^2)].
    """

    k_mild: float               # ug/(m.mm^2) per N/mm^2
    mild_severe: float          # N/mm^2, regime boundary
    severe: float               # ug/(m.mm^2), the severe plateau
    severe_catastrophic: float  # N/mm^2, regime boundary
    k_catastrophic: float       # ug/(m.mm^2) per N/mm^2
    c_catastrophic: float       # ug/(m.mm^2), the catastrophic line's offset (subtracted)


@dataclass(frozen=True)
class RcfCoefficients:
    """The WLRM RCF damage function (model.md §2.6, W-3): piecewise linear in T-gamma [N]."""

    onset: float    # N: no damage below
    peak_at: float  # N: damage rises linearly to its peak here
    zero_at: float  # N: ... and falls linearly to 0 here (wear-dominated beyond)
    peak: float     # damage per axle passage at peak_at (1)


@dataclass(frozen=True)
class CoefficientSet:
    """A named pair of wear and RCF coefficients, with the material and the sources."""

    name: str
    material: str
    source: str
    wear: UsfdCoefficients
    rcf: RcfCoefficients


BUILTIN: Mapping[str, CoefficientSet] = {
    "usfd_r8t": CoefficientSet(
        name="usfd_r8t",
        material="wear: R8T wheel steel against UIC60 900A rail (twin-disc, dry); "
                 "RCF: BS11 normal-grade rail (WLRM)",
        source="Lewis & Dwyer-Joyce 2004 / Braghin et al. 2006 (USFD wear function); "
               "Burstow 2004, RSSB WLRM RCF damage function (docs/model.md §2.6)",
        wear=UsfdCoefficients(k_mild=5.3, mild_severe=10.4, severe=55.0,
                              severe_catastrophic=77.2, k_catastrophic=61.9,
                              c_catastrophic=4778.7),
        rcf=RcfCoefficients(onset=15.0, peak_at=65.0, zero_at=175.0, peak=5.0e-5)),
}
DEFAULT_SET = "usfd_r8t"


# ---------------------------------------------------------------------- the functions
def usfd_published(x: Any, c: UsfdCoefficients) -> np.ndarray:
    """USFD wear rate [ug/(m.mm^2)] at ``x = T-gamma/A`` [N/mm^2] (W-1, W-2).

    As published, except where the catastrophic line would drop below the severe
    plateau just past ``severe_catastrophic`` (with the R8T numbers it passes 0 there,
    not 55): the plateau holds until the line crosses it (W-2), so the rate never
    falls as T-gamma/A rises. The small step at ``mild_severe`` (5.3*10.4 = 55.12 vs
    55.0) is the published one and is kept. ``x <= 0`` gives 0.
    """
    x = np.maximum(np.asarray(x, dtype=float), 0.0)
    mild = c.k_mild * x
    upper = np.maximum(c.severe, c.k_catastrophic * x - c.c_catastrophic)
    severe_or_more = np.where(x <= c.severe_catastrophic, c.severe, upper)
    return np.where(x < c.mild_severe, mild, severe_or_more)


def usfd_regime(x: Any, c: UsfdCoefficients) -> np.ndarray:
    """0 mild, 1 severe, 2 catastrophic at ``x = T-gamma/A`` [N/mm^2] (the published bounds)."""
    x = np.asarray(x, dtype=float)
    return np.where(x < c.mild_severe, 0, np.where(x <= c.severe_catastrophic, 1, 2))


def wear_rate(t_gamma: Any, area: Any, c: UsfdCoefficients) -> np.ndarray:
    """USFD wear rate [kg/(m.m^2)] of patches with T-gamma [N] and Hertz area [m^2].

    A patch without contact (``area <= 0``) has rate 0; negative T-gamma (not
    dissipative: rounding) counts as 0.
    """
    tg = np.asarray(t_gamma, dtype=float)
    a = np.asarray(area, dtype=float)
    has = a > 0.0
    x = np.where(has, tg / np.where(has, a, 1.0), 0.0) / N_PER_MM2
    return np.where(has, usfd_published(x, c), 0.0) * UG_PER_M_MM2


def mass_loss(t_gamma: Any, area: Any, c: UsfdCoefficients) -> np.ndarray:
    """Mass worn per metre rolled [kg/m]: :func:`wear_rate` x area (W-4)."""
    return wear_rate(t_gamma, area, c) * np.maximum(np.asarray(area, dtype=float), 0.0)


def rcf_damage(t_gamma: Any, c: RcfCoefficients) -> np.ndarray:
    """WLRM RCF damage per axle passage (1) at T-gamma [N] (W-3); continuous, >= 0."""
    tg = np.asarray(t_gamma, dtype=float)
    rise = c.peak * (tg - c.onset) / (c.peak_at - c.onset)
    fall = c.peak * (c.zero_at - tg) / (c.zero_at - c.peak_at)
    return np.maximum(np.minimum(rise, fall), 0.0)


# ---------------------------------------------------------------------- coefficient sets
_TOP_KEYS = ("name", "material", "source", "wear", "rcf")
_ORDER = {"wear": (("mild_severe", "severe_catastrophic"),),
          "rcf": (("onset", "peak_at"), ("peak_at", "zero_at"))}


def _section(label: str, sec: str, body: Any, cls: type, problems: list[str]) -> Any:
    names = [f.name for f in fields(cls)]
    if not isinstance(body, dict):
        problems.append(f"{label}: [{sec}] is required, a table with keys {', '.join(names)}")
        return None
    vals: dict[str, float] = {}
    for key in body:
        if key not in names:
            problems.append(f"{label}: {sec}.{key}: unknown key (valid: {', '.join(names)})")
    for key in names:
        if key not in body:
            problems.append(f"{label}: {sec}.{key} is required")
            continue
        v = body[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            problems.append(f"{label}: {sec}.{key} = {v!r}: expected a finite number")
        elif v < 0:
            problems.append(f"{label}: {sec}.{key} = {v!r}: negative; allowed >= 0")
        else:
            vals[key] = float(v)
    for lo, hi in _ORDER[sec]:
        if lo in vals and hi in vals and not vals[lo] < vals[hi]:
            problems.append(f"{label}: {sec}.{hi} = {vals[hi]:g} must exceed {sec}.{lo} = "
                            f"{vals[lo]:g} (regime boundaries in increasing order)")
    return cls(**vals) if len(vals) == len(names) and not problems else None


def coefficients_from_dict(data: Mapping[str, Any], label: str) -> CoefficientSet:
    """A validated set from parsed TOML (``label`` names the file in messages)."""
    problems: list[str] = []
    for key in data:
        if key not in _TOP_KEYS:
            problems.append(f"{label}: {key}: unknown key (valid: {', '.join(_TOP_KEYS)})")
    wear = _section(label, "wear", data.get("wear"), UsfdCoefficients, problems)
    rcf = _section(label, "rcf", data.get("rcf"), RcfCoefficients, problems)
    if problems or wear is None or rcf is None:
        raise CoefficientError("\n  - ".join(problems))
    text = {k: str(data.get(k, "")) for k in ("name", "material", "source")}
    return CoefficientSet(name=text["name"] or Path(label).stem, material=text["material"],
                          source=text["source"], wear=wear, rcf=rcf)


def load_coefficients(spec: str, base: Path | None = None) -> CoefficientSet:
    """The set ``spec`` names: a key of :data:`BUILTIN`, or a TOML file (relative to
    ``base``, the scenario's folder). Raises :class:`CoefficientError`."""
    if spec in BUILTIN:
        return BUILTIN[spec]
    if not spec.endswith(".toml"):
        raise CoefficientError(f"unknown coefficient set {spec!r}; allowed: "
                               f"{', '.join(BUILTIN)}, or a path to a .toml file")
    path = Path(spec)
    if not path.is_absolute() and base is not None:
        path = base / path
    if not path.is_file():
        raise CoefficientError(f"{path}: no such coefficient-set file")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise CoefficientError(f"{path}: not valid TOML: {exc}") from exc
    return coefficients_from_dict(data, str(path))
