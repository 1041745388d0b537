"""Scenarios: TOML files with a unit on every dimensional value.

A scenario file has the sections below; every dimensional value is a string
with its unit, parsed by pint (``"150 ft"``, ``"10 deg"``, ``"45 ft/s"``,
``"1.0e7 lbf/ft"``) and converted to SI on load. ``lb`` is pound *mass* in pint:
forces are ``lbf``. :func:`load_scenario` collects every problem (unknown key
with the nearest valid one, missing or wrong unit, value out of range, bad
choice) and raises one :class:`ScenarioError` naming file, key, value and what
is allowed. The ``[track]``, ``[vehicle]`` and ``[contact]`` keys set FMU
parameters (:mod:`.parameter_binding`) and take their unit, default and allowed
values from those parameters' table rows, so a scenario refuses exactly what the
FMU refuses, in the same words; the track layout's rules between values (a
spiral at most a quarter circle, the cant angle) are the layout's own
(``geometry.TrackLayout``), checked on loading.

.. code-block:: toml

    [scenario]            # name (default: file stem), description
    [track]               # layout, hand, tangent, spiral, curve_length, exit_spiral,
                          # degrees | radius, superelevation, contact_spacing,
                          # rail_stiffness, rail_damping
    [vehicle]             # speed ("45 ft/s" or "balance"), truck, axle_torque
    [contact]             # profile, friction, creep_law ("kalker_cubic" | "fastsim")
    [run]                 # t_end, engine (the default engine of a run; the registry's names)
    [output]              # decimation
    [step]                # policy + its params, switch_tolerance, max_rejections
    [wear]                # coefficients: a built-in set ("usfd_r8t") or a .toml file
                          # (relative to the scenario), model.md §2.6
    [fmu.<role>]          # path, parameters = {name = value-with-unit | number | string}
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from railcosim.fmus.common.units import FT

from ..errors import ScenarioError
from ..report.wear import DEFAULT_SET
from .scenario_file import check_scenario_path
from .scenario_schema import POLICY_KEYS, SCHEMA
from .scenario_sections import (
    check_layout,
    curve_radius,
    read_fmu_tables,
    read_sections,
    resolve_speed,
    unused_step_keys,
    wear_set,
)
from .scenario_spec import Scenario, TrackSpec

#: Vehicle geometry used by t_end = 'auto' (the paper's Table 1).
L_S = 23.75 * FT
B_HALF = 3.75 * FT


def _bare_set_problem(key: str, text: str) -> str:
    """The message for ``--set key=value`` without its section, with the key it meant."""
    secs = [sec for sec, keys in SCHEMA.items() if key.strip() in keys]
    if len(secs) == 1:
        hint = f"; did you mean --set {secs[0]}.{key.strip()}={text}?"
    elif secs:
        hint = f"; {key.strip()!r} is a key of " + ", ".join(f"[{s}]" for s in secs)
    else:
        hint = f"; sections: {', '.join([*SCHEMA, 'fmu'])}"
    return f"--set {key}={text}: --set needs section.key (the TOML table and its key){hint}"


def set_dotted(data: dict, dotted: str, text: str) -> None:
    """Apply ``--set key=value``: ``value`` read as a TOML value, else as a string."""
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    parts = dotted.split(".")
    node = data
    for p in parts[:-1]:
        node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise ScenarioError(f"--set {dotted}: {p!r} is not a table")
    node[parts[-1]] = value


def load_scenario(path: Path | str, overrides: Mapping[str, str] | None = None) -> Scenario:
    """Read and validate a scenario file; ``overrides`` are ``dotted.key -> value text``."""
    path = Path(path)
    check_scenario_path(path)
    bare = [_bare_set_problem(k, v) for k, v in (overrides or {}).items() if "." not in k]
    if bare:
        raise ScenarioError("\n".join(bare))
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text: {exc}") from exc
    for k, v in (overrides or {}).items():
        set_dotted(data, k, v)
    return scenario_from_dict(data, source=path, overridden=overrides)


def scenario_from_dict(data: Mapping[str, Any], source: Path | None = None,
                       overridden: Mapping[str, str] | None = None) -> Scenario:
    """Validate a parsed scenario; one :class:`ScenarioError` listing every problem.

    ``overridden``: the ``--set`` keys (dotted) and texts; a problem with one of them
    names the override, not the file. The sections are read by
    :mod:`.scenario_sections`.
    """
    label = str(source) if source is not None else "<scenario>"
    sets = {k.strip(): v for k, v in (overridden or {}).items()}
    problems: list[str] = []
    values, from_sets = read_sections(data, label, sets, problems)
    raw_track = data.get("track", {}) if isinstance(data.get("track"), dict) else {}
    radius = curve_radius(values["track"], raw_track, label, problems)
    pol = values["step"].get("policy", "paper")
    unused_step_keys(data.get("step", {}) if isinstance(data.get("step"), dict) else {}, pol,
                     label, sets, problems)
    fmu_paths, fmu_params = read_fmu_tables(data.get("fmu", {}), label, source, problems)
    wear = wear_set(label, source, values["wear"].get("coefficients", DEFAULT_SET), problems)
    if problems:
        where = (f"the --set override(s) of scenario {label}" if from_sets == len(problems)
                 else f"scenario {label}" + (" and its --set override(s)" if from_sets else ""))
        raise ScenarioError(f"{len(problems)} problem(s) in {where}:\n  - "
                            + "\n  - ".join(problems))
    sp = values["track"]
    track = TrackSpec(
        layout=sp["layout"], hand=sp["hand"], tangent_length_m=sp["tangent"],
        spiral_length_m=sp["spiral"], curve_length_m=sp["curve_length"],
        exit_spiral_length_m=sp["exit_spiral"], radius_m=float(radius),
        degrees=sp.get("degrees"), superelevation_m=sp["superelevation"],
        contact_spacing_m=sp["contact_spacing"], rail_stiffness_N_per_m=sp["rail_stiffness"],
        rail_damping_Ns_per_m=sp["rail_damping"],
    )
    check_layout(track, label, raw_track)
    speed, is_balance = resolve_speed(values["vehicle"].get("speed"), track, label)
    t_end = values["run"].get("t_end")
    if t_end == "auto":
        t_end = auto_end_time(track, speed, values["run"]["settling"])
    policy_params = {k: values["step"][k] for k in POLICY_KEYS[pol]}
    name = values["scenario"].get("name") or (source.stem if source is not None else "scenario")
    return Scenario(
        name=name, source=source, description=values["scenario"].get("description", ""),
        track=track, speed_m_s=speed, speed_is_balance=is_balance,
        truck=values["vehicle"]["truck"], profile=values["contact"]["profile"],
        friction=values["contact"]["friction"], axle_torque_Nm=values["vehicle"]["axle_torque"],
        creep_law=values["contact"]["creep_law"],
        t_end_s=float(t_end), default_engine=values["run"]["engine"],
        decimation=values["output"]["decimation"], policy=pol,
        policy_params=MappingProxyType(policy_params),
        switch_tolerance_s=values["step"]["switch_tolerance"],
        max_rejections=values["step"]["max_rejections"],
        fmu_paths=MappingProxyType(fmu_paths),
        fmu_parameters=MappingProxyType({k: MappingProxyType(v) for k, v in fmu_params.items()}),
        raw=MappingProxyType(dict(data)), wear=wear,
    )


def auto_end_time(track: TrackSpec, speed: float, settling: float) -> float:
    """End time [s]: the rear wheelset reaches the body of the curve, plus ``settling``.

    The leading wheelset starts at the beginning of the entry spiral (as in the paper);
    the rear one trails it by ``2 (l_s + b)`` = 55 ft.
    """
    return (track.spiral_length_m + 2.0 * (L_S + B_HALF)) / speed + settling
