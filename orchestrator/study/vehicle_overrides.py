"""Vehicle parameter overrides, checked as a run checks them (model.md §3.1).

A run changes a Table 1 parameter through the Vehicle FMU's ``overrides`` parameter
(``fmu.vehicle.parameters.overrides = "k_px = 1.2e5 lbf/ft; ..."``), which its
``configure`` reads with ``parameter_set.parse_override`` and validates against
``parameter_set.SCHEMA``. ``railcosim stability --vehicle-param`` and ``railcosim
sweep --study stability --vary vehicle.<key>=...`` go the same way: their items
become pieces of that text (:func:`vehicle_param_pieces`, :func:`vehicle_override`),
appended to the scenario's own (:func:`with_vehicle_overrides`), and
:func:`vehicle_problem` runs the Vehicle's own check before anything is computed. A
name that is not a Table 1 key the model reads is refused with where it is set
instead (a scenario key, an FMU parameter, a weight for a mass).
"""

from __future__ import annotations

import difflib
import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

from railcosim.fmus.common.parameters import ParameterError, defaults
from railcosim.fmus.vehicle.parameter_set import (
    SCHEMA,
    VehicleParameterError,
    parse_override,
    si_spelling,
)
from railcosim.fmus.vehicle.parameters import PARAMETERS as VEHICLE_PARAMETERS
from railcosim.fmus.vehicle.parameters import vehicle_from_values

from ..errors import RailcosimError
from .parameter_binding import scenario_key
from .scenario_spec import Scenario
from .stability_run import tangent_system

#: the ``--set`` key of the Vehicle FMU's overrides text
VEHICLE_OVERRIDES_KEY = "fmu.vehicle.parameters.overrides"
#: VehicleParams fields given in the parameter sets as a weight (model.md §0: m = W / g0)
_WEIGHT_OF_MASS = {"m_w": "W_w", "m_T": "W_T", "m_c": "W_c"}
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def vehicle_override(name: str, text: str) -> str:
    """``k_px`` and ``"1.2e5lb/ft"`` -> ``"k_px = 1.2e5 lb/ft"`` (the Vehicle FMU's form)."""
    m = _NUMBER.match(text)
    return f"{name} = {m.group(1)} {m.group(2)}".rstrip() if m else f"{name} = {text.strip()}"


def unknown_name_problem(name: str) -> str | None:
    """Why ``name`` cannot be overridden as a Table 1 key, with where it is set; None
    when it is a key the model reads."""
    spec = SCHEMA.get(name)
    if spec is not None:
        if spec.used:
            return None
        return (f"{name} is in Table 1 for completeness but the model does not use it "
                "(model.md §3.1): overriding it would change nothing")
    if name in _WEIGHT_OF_MASS:
        return (f"the parameter sets give the weight {_WEIGHT_OF_MASS[name]} (m = W / g0, "
                f"model.md §0); override {_WEIGHT_OF_MASS[name]} in N")
    if name in {p.name for p in VEHICLE_PARAMETERS}:
        key = scenario_key("vehicle", name)
        where = (f"the scenario key {key} (--set {key}=...)" if key is not None
                 else f"--set fmu.vehicle.parameters.{name}=...")
        return f"{name} is a Vehicle FMU parameter, not a Table 1 key: set it with {where}"
    keys = [k for k, s in SCHEMA.items() if s.used]
    near = difflib.get_close_matches(name, keys, n=1, cutoff=0.6)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    return f"not a vehicle parameter{hint}; allowed (Table 1): {', '.join(keys)}"


def vehicle_param_pieces(items: Mapping[str, str], option: str = "--vehicle-param"
                         ) -> list[str]:
    """``{"k_b2": "1355.8"}`` -> ``["k_b2 = 1355.8 N*m/rad"]``: a value without a unit is SI
    (the key's SI unit is written out); a list is written ``[0.01, 0.02]`` (SI) or with a
    unit after the bracket. Raises :class:`RailcosimError` listing every bad name."""
    problems, pieces = [], []
    for name, text in items.items():
        why = unknown_name_problem(name)
        if why is not None:
            problems.append(f"{option} {name}={text}: {why}")
            continue
        piece = vehicle_override(name, text)
        try:
            (value, unit), = parse_override(piece).values()
        except VehicleParameterError as exc:
            problems.append(f"{option} {name}={text}: {exc}")
            continue
        pieces.append(piece if unit else f"{piece} {si_spelling(SCHEMA[name].dimension)}")
    if problems:
        raise RailcosimError("\n".join(problems))
    return pieces


def with_vehicle_overrides(sc_overrides: Mapping[str, str], base: Scenario,
                           pieces: Sequence[str]) -> dict[str, str]:
    """The scenario overrides with ``pieces`` appended to the Vehicle FMU's ``overrides``
    (after the scenario's own, which they replace key by key)."""
    if not pieces:
        return dict(sc_overrides)
    own = str(base.fmu_parameters.get("vehicle", {}).get("overrides", "") or "")
    text = "; ".join([p for p in (own.strip(),) if p] + list(pieces))
    return {**sc_overrides, VEHICLE_OVERRIDES_KEY: json.dumps(text)}


def vehicle_problem(sc: Scenario, fmu_dir: str | Path | None) -> str | None:
    """The Vehicle FMU's own complaint about ``sc``'s vehicle parameters, or None.

    The values go through the Vehicle's parameter table and ``vehicle_from_values``,
    the pure functions its ``configure`` runs. The speed is left out: a stability point
    sets it in the linear model, over a range the run's bound does not cover."""
    system = tangent_system(sc, fmu_dir=None if fmu_dir is None else Path(fmu_dir))
    values = defaults(VEHICLE_PARAMETERS)
    values.update({k: v for k, v in system.components["vehicle"].parameters.items()
                   if k in values and k != "speed"})
    try:
        vehicle_from_values(values)
    except (ParameterError, RailcosimError, ValueError) as exc:
        return str(exc)
    return None
