"""The readers of a parsed scenario's sections, for
:func:`~railcosim.orchestrator.study.scenario.scenario_from_dict`.

Each appends its problems (file or ``--set`` and key named, the value and what is
allowed) to the caller's list, so that one
:class:`~railcosim.orchestrator.errors.ScenarioError` lists them all: the keys of
every schema section against :data:`.scenario_schema.SCHEMA` with the defaults
(:func:`read_sections`), the curve's radius (``[track]``, :func:`curve_radius`), the
step keys the policy does not read (``[step]``, :func:`unused_step_keys`), the
``[fmu.<role>]`` tables (:func:`read_fmu_tables`) and the wear coefficients
(``[wear]``, :func:`wear_set`). After them, the rules between values:
:func:`check_layout` (``[track]``) and :func:`resolve_speed` (``[vehicle]``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from railcosim.fmus.common.parameters import Bounds
from railcosim.fmus.track.geometry import (
    TrackParameterError,
    balance_speed,
    layout_from_values,
    radius_from_degrees,
)

from ..errors import ScenarioError
from ..report.wear import CoefficientError, CoefficientSet, load_coefficients
from . import parameter_binding as binding
from .scenario_schema import COMMON_STEP_KEYS, FMU_KEYS, POLICY_KEYS, REQUIRED, ROLES, SCHEMA
from .scenario_spec import TrackSpec
from .scenario_values import check_value, fmt_value, fmu_value, unknown_key


def read_sections(data: Mapping[str, Any], label: str, sets: Mapping[str, str],
                  problems: list[str]) -> tuple[dict[str, dict[str, Any]], int]:
    """``(values by section and key, SI, with the defaults; how many problems came from
    the --set overrides)`` of every schema section of ``data``; the required keys missing."""
    from_sets = 0
    values: dict[str, dict[str, Any]] = {s: {} for s in SCHEMA}
    sections = [*SCHEMA, "fmu"]
    for sec, body in data.items():
        if sec == "fmu":
            continue
        if sec not in SCHEMA:
            problems.append(unknown_key(label, sec, sections))
            continue
        if not isinstance(body, dict):
            problems.append(f"{label}: [{sec}] must be a table, got {fmt_value(body)}")
            continue
        for key, value in body.items():
            dotted = f"{sec}.{key}"
            by_set = dotted in sets
            from_sets += by_set
            if key not in SCHEMA[sec]:
                problems.append(unknown_key(f"--set {dotted}={sets[dotted]}: [{sec}]" if by_set
                                            else f"{label}: [{sec}]", key, list(SCHEMA[sec])))
                continue
            where = f"--set {dotted}" if by_set else f"{label}: {dotted}"
            n_before = len(problems)
            v = check_value(where, SCHEMA[sec][key], value, problems)
            from_sets -= by_set and len(problems) == n_before
            if v is not None:
                values[sec][key] = v
    for sec, keys in SCHEMA.items():
        for key, spec in keys.items():
            present = isinstance(data.get(sec), dict) and key in data[sec]
            if not present:
                if spec.default is None and key in REQUIRED.get(sec, ()):
                    problems.append(f"{label}: {sec}.{key} is required"
                                    + (f" ({spec.help})" if spec.help else
                                       f"; allowed: {', '.join(spec.choices)}"
                                       if spec.choices else ""))
                elif spec.default is not None:
                    values[sec].setdefault(key, spec.default)
    return values, from_sets


def curve_radius(track: Mapping[str, Any], raw_track: Mapping[str, Any], label: str,
                 problems: list[str]) -> float | None:
    """The curve's radius [m] from exactly one of ``track.degrees`` and ``track.radius``
    (1e6 m on tangent track); None after a problem."""
    if track.get("layout", "curve") != "curve":
        return 1.0e6
    has_deg, has_rad = "degrees" in raw_track, "radius" in raw_track
    if has_deg == has_rad:
        problems.append(f"{label}: track: give exactly one of track.degrees "
                        f"(e.g. \"10 deg\") and track.radius (e.g. \"575 ft\"); "
                        f"got {'both' if has_deg else 'neither'}")
    elif has_deg and "degrees" in track:
        return radius_from_degrees(track["degrees"])
    elif has_rad and "radius" in track:
        return track["radius"]
    return None


def unused_step_keys(step: Mapping[str, Any], policy: str, label: str,
                     sets: Mapping[str, str], problems: list[str]) -> None:
    """A problem for each ``[step]`` key that ``policy`` does not read."""
    for key in step:
        used = COMMON_STEP_KEYS + POLICY_KEYS.get(policy, ())
        if "step.policy" in sets and f"step.{key}" not in sets:
            continue  # --set step.policy replaces the file's policy and its step keys
        if key in SCHEMA["step"] and key not in used:
            src = f"--set step.{key}" if f"step.{key}" in sets else f"{label}: step.{key}"
            problems.append(f"{src} is not used by policy {policy!r} "
                            f"(its keys: {', '.join(POLICY_KEYS.get(policy, ()))})")


def read_fmu_tables(fmu: Any, label: str, source: Path | None, problems: list[str]
                    ) -> tuple[dict[str, Path], dict[str, dict[str, Any]]]:
    """``(FMU path by role, extra FMU parameters by role)`` of the ``[fmu.<role>]``
    tables; a relative path is the scenario file's neighbour where that exists."""
    fmu_paths: dict[str, Path] = {}
    fmu_params: dict[str, dict[str, Any]] = {}
    if not isinstance(fmu, dict):
        problems.append(f"{label}: [fmu] must be a table")
        fmu = {}
    for role, body in fmu.items():
        if role not in ROLES:
            problems.append(unknown_key(f"{label}: [fmu]", role, list(ROLES)))
            continue
        if not isinstance(body, dict):
            problems.append(f"{label}: [fmu.{role}] must be a table")
            continue
        for key, value in body.items():
            if key not in FMU_KEYS:
                problems.append(unknown_key(f"{label}: [fmu.{role}]", key, list(FMU_KEYS)))
            elif key == "path":
                if not isinstance(value, str):
                    problems.append(f"{label}: fmu.{role}.path = {fmt_value(value)}: "
                                    "expected a string")
                else:
                    p = Path(value)
                    if not p.is_absolute() and source is not None:
                        p = (source.parent / p) if (source.parent / p).exists() else p
                    fmu_paths[role] = p
            else:
                if not isinstance(value, dict):
                    problems.append(f"{label}: fmu.{role}.parameters must be a table")
                    continue
                fmu_params[role] = {
                    pname: fmu_value(f"{label}: fmu.{role}.parameters.{pname}", pval, problems)
                    for pname, pval in value.items()}
    return fmu_paths, fmu_params


def wear_set(label: str, source: Path | None, spec: str,
             problems: list[str]) -> CoefficientSet | None:
    """The ``[wear] coefficients`` set, its problems (file and key named) appended."""
    try:
        return load_coefficients(spec, source.parent if source is not None else None)
    except CoefficientError as exc:
        problems.append(f"{label}: wear.coefficients = {fmt_value(spec)}: {exc}")
        return None


def check_layout(track: TrackSpec, label: str, raw_track: Mapping[str, Any]) -> None:
    """The layout's rules between values, as Track.fmu checks them (a spiral at most a
    quarter circle, the cant angle); the error names the scenario key."""
    try:
        layout_from_values(binding.parameters(track))
    except TrackParameterError as exc:
        key = binding.scenario_key("track", exc.name or "") or "track"
        if key == "track.radius" and "degrees" in raw_track:
            key = "track.degrees"  # the radius resolved from the degrees given
        raise ScenarioError(f"{label}: {key}: {exc}") from exc


def resolve_speed(speed: Any, track: TrackSpec, label: str) -> tuple[float, bool]:
    """``(speed [m/s], is balance)``: ``"balance"`` resolved on the curve, checked
    against ``vehicle.speed``'s bounds."""
    is_balance = speed == "balance"
    if is_balance:
        try:
            speed = balance_speed(track.radius_m, track.superelevation_m,
                                  track.contact_spacing_m)
        except ValueError as exc:
            raise ScenarioError(f"{label}: vehicle.speed = \"balance\": {exc}") from exc
        if track.layout == "tangent":
            raise ScenarioError(f"{label}: vehicle.speed = \"balance\" needs a curve layout")
    speed_key = SCHEMA["vehicle"]["speed"]
    if not (speed_key.bounds or Bounds()).contains(float(speed)):
        raise ScenarioError(f"{label}: vehicle.speed = \"balance\" ({float(speed):g} m/s): out "
                            f"of range; allowed: {(speed_key.bounds or Bounds()).text('m/s')}")
    return float(speed), is_balance
