"""Where each scenario value goes: the FMU parameter it sets, by role.

The three FMUs' parameter tables (``fmus/track/parameters.py``,
``fmus/wheelrail/parameters.py``, ``fmus/vehicle/parameters.py``)
are the contract: a scenario key bound here takes its unit, default and allowed
values from the row of its first target (``scenario_schema.SCHEMA``), and
:func:`role_values` gives the values a run sets on each role, by the names the
rows give. An FMU that plays a role (the default build or a scenario's
``[fmu.<role>] path``) takes them under these names; a required one it lacks is
reported by the master's interface check, an optional one is set only where the
FMU has it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from railcosim.fmus.common.parameters import Param, defaults, rows
from railcosim.fmus.track.parameters import PARAMETERS as TRACK_PARAMETERS
from railcosim.fmus.vehicle.parameters import PARAMETERS as VEHICLE_PARAMETERS
from railcosim.fmus.wheelrail.parameters import PARAMETERS as WHEELRAIL_PARAMETERS

from .scenario_spec import Scenario, TrackSpec

#: The parameter table of each role's default FMU.
ROLE_PARAMETERS: Mapping[str, tuple[Param, ...]] = MappingProxyType({
    "track": TRACK_PARAMETERS, "wheelrail": WHEELRAIL_PARAMETERS, "vehicle": VEHICLE_PARAMETERS,
})
_ROWS = {role: rows(table) for role, table in ROLE_PARAMETERS.items()}


@dataclass(frozen=True)
class Target:
    """An FMU parameter a scenario value sets; ``required``: every FMU in the role takes it."""

    role: str
    name: str
    required: bool = True


def _t(role: str, name: str, required: bool = True) -> tuple[Target, ...]:
    return (Target(role, name, required),)


#: scenario ``section.key`` -> the FMU parameters it sets (the first one's row is the key's)
SCENARIO_TARGETS: Mapping[str, tuple[Target, ...]] = MappingProxyType({
    "track.layout": _t("track", "layout"),
    "track.hand": _t("track", "hand"),
    # the leading wheelset starts at the entry spiral (the study's assumption 1)
    "track.tangent": (Target("track", "tangent_length"), Target("vehicle", "s0", False)),
    "track.spiral": _t("track", "spiral_length"),
    "track.curve_length": _t("track", "curve_length"),
    "track.exit_spiral": _t("track", "exit_spiral_length"),
    "track.degrees": _t("track", "curve_degrees"),
    "track.radius": _t("track", "curve_radius"),
    "track.superelevation": _t("track", "superelevation"),
    "track.contact_spacing": _t("track", "contact_spacing"),
    "track.rail_stiffness": _t("track", "k_rail"),
    "track.rail_damping": _t("track", "c_rail"),
    "vehicle.speed": _t("vehicle", "speed"),
    "vehicle.truck": _t("vehicle", "truck_design"),
    "vehicle.axle_torque": _t("vehicle", "axle_torque"),
    "contact.profile": (Target("wheelrail", "profile_pair"), Target("vehicle", "profile", False)),
    "contact.friction": _t("wheelrail", "mu"),
    "contact.creep_law": _t("wheelrail", "creep_law", False),
})


def row(key: str) -> Param:
    """The table row a bound scenario key (``"track.spiral"``) takes its contract from."""
    first = SCENARIO_TARGETS[key][0]
    return _ROWS[first.role][first.name]


def scenario_key(role: str, name: str) -> str | None:
    """The scenario key that sets ``role``'s parameter ``name`` (None: none does)."""
    return next((key for key, targets in SCENARIO_TARGETS.items()
                 if any(t.role == role and t.name == name for t in targets)), None)


def track_values(track: TrackSpec) -> dict[str, Any]:
    """The bound ``track.*`` values of a scenario's track, by scenario key, SI.

    A curve reaches Track.fmu as its radius (``degrees`` resolved by the 100 ft
    chord, T-1, on loading), with ``curve_degrees = 0`` (its "use curve_radius");
    on tangent track neither is set.
    """
    out: dict[str, Any] = {
        "track.layout": track.layout, "track.hand": track.hand,
        "track.tangent": track.tangent_length_m, "track.spiral": track.spiral_length_m,
        "track.curve_length": track.curve_length_m,
        "track.exit_spiral": track.exit_spiral_length_m,
        "track.superelevation": track.superelevation_m,
        "track.contact_spacing": track.contact_spacing_m,
        "track.rail_stiffness": track.rail_stiffness_N_per_m,
        "track.rail_damping": track.rail_damping_Ns_per_m,
    }
    if track.layout == "curve":
        out["track.radius"] = track.radius_m
        out["track.degrees"] = 0.0
    return out


def parameters(track: TrackSpec) -> dict[str, Any]:
    """Every Track.fmu parameter for ``track``: the scenario's values, else the defaults."""
    out = defaults(TRACK_PARAMETERS)
    for key, value in track_values(track).items():
        out[SCENARIO_TARGETS[key][0].name] = value
    return out


def scenario_values(sc: Scenario) -> dict[str, Any]:
    """The bound values of ``sc`` by scenario key, SI (see :func:`track_values`)."""
    return {
        **track_values(sc.track),
        "vehicle.speed": sc.speed_m_s, "vehicle.truck": sc.truck,
        "vehicle.axle_torque": sc.axle_torque_Nm, "contact.profile": sc.profile,
        "contact.friction": sc.friction, "contact.creep_law": sc.creep_law,
    }


def role_values(sc: Scenario, parameter_names: Mapping[str, set[str] | None] | None = None
                ) -> dict[str, dict[str, Any]]:
    """role -> {FMU parameter: value} that ``sc`` sets.

    ``parameter_names``: the parameters each role's FMU has (None or absent: the
    default FMU's table); an optional target is set only where the FMU has it.
    """
    names = dict(parameter_names or {})
    out: dict[str, dict[str, Any]] = {role: {} for role in ROLE_PARAMETERS}
    for key, value in scenario_values(sc).items():
        for t in SCENARIO_TARGETS[key]:
            have = names.get(t.role)
            if have is None:
                have = set(_ROWS[t.role])
            if t.required or t.name in have:
                out[t.role][t.name] = value
    return out
