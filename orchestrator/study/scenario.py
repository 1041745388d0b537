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

import difflib
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

from railcosim.fmus.common.parameters import Bounds
from railcosim.fmus.common.units import FT, starts_with_number

from ..engines.registry import DEFAULT_ENGINE, ENGINES
from ..errors import ScenarioError
from ..report.wear import DEFAULT_SET, CoefficientError, CoefficientSet, load_coefficients
from . import parameter_binding as binding

_UREG = None


def ureg():
    """The shared pint registry (created on first use)."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


POLICIES = ("paper", "coarse_tread", "fixed", "step_doubling")
ROLES = ("track", "wheelrail", "vehicle")


@dataclass(frozen=True)
class Key:
    """Schema of one key: ``kind`` is 'quantity', 'number', 'int', 'choice', 'string'.

    ``unit``: the unit a quantity converts to (pint's spelling); ``shown_unit``: the
    one messages write (the FMU's, for a key bound to an FMU parameter).
    """

    kind: str
    unit: str | None = None
    default: Any = None
    bounds: Bounds | None = None
    choices: tuple[str, ...] = ()
    also: tuple[str, ...] = ()  # accepted literal strings (e.g. "balance")
    help: str = ""
    shown_unit: str = ""


def _q(unit: str, default: Any, low: float | None = None, high: float | None = None,
       low_inclusive: bool = False, **kw: Any) -> Key:
    """A scenario-only quantity key."""
    return Key("quantity", unit, default, Bounds(low, high, not low_inclusive), **kw)


def _bound(key: str, *, required: bool = False, **kw: Any) -> Key:
    """The key ``section.key`` bound to an FMU parameter: its row's unit, default, bounds.

    ``required``: the scenario must give it (the row's default is not used).
    """
    p = binding.row(key)
    default = None if required else p.default
    if p.type == "String":
        return Key("choice", default=default, choices=p.choices, **kw)
    if p.display_unit:
        return Key("quantity", p.quantity or p.unit.replace(".", "*"), default, p.bounds,
                   shown_unit=p.display_unit, **kw)
    return Key("number", default=default, bounds=p.bounds, **kw)


SCHEMA: Mapping[str, Mapping[str, Key]] = MappingProxyType({
    "scenario": {
        "name": Key("string", help="run name (default: file stem)"),
        "description": Key("string", default=""),
    },
    "track": {
        "layout": _bound("track.layout"),
        "hand": _bound("track.hand"),
        "tangent": _bound("track.tangent", help="tangent before the entry spiral"),
        "spiral": _bound("track.spiral"),
        "curve_length": _bound("track.curve_length"),
        "exit_spiral": _bound("track.exit_spiral"),
        "degrees": _bound("track.degrees", required=True,
                          help="degrees of curvature (100 ft chord), e.g. '10 deg'"),
        "radius": _bound("track.radius", required=True),
        "superelevation": _bound("track.superelevation", help="cant height, e.g. '6 in'"),
        "contact_spacing": _bound("track.contact_spacing"),
        "rail_stiffness": _bound("track.rail_stiffness", help="lateral, e.g. '1.0e7 lbf/ft'"),
        "rail_damping": _bound("track.rail_damping", help="lateral, e.g. '1.0e4 lbf*s/ft'"),
    },
    "vehicle": {
        "speed": _bound("vehicle.speed", required=True, also=("balance",),
                        help="e.g. '45 ft/s' or 'balance'"),
        "truck": _bound("vehicle.truck", required=True),
        "axle_torque": _bound("vehicle.axle_torque", help="drive torque on every axle"),
    },
    "contact": {
        "profile": _bound("contact.profile", required=True),
        "friction": _bound("contact.friction"),
        "creep_law": _bound("contact.creep_law"),
    },
    "run": {
        "t_end": _q("s", None, low=0.0, high=600.0, also=("auto",),
                    help="end time, or 'auto' (rear wheelset in the curve + settling)"),
        "settling": _q("s", 1.5, low=0.0, high=60.0, low_inclusive=True,
                       help="with t_end = 'auto': time after the rear wheelset enters the curve"),
        "engine": Key("choice", choices=tuple(ENGINES), default=DEFAULT_ENGINE,
                      help="the engine a run uses unless it names one (--engine)"),
    },
    "output": {
        "decimation": Key("int", default=1, bounds=Bounds(1, 10**6, low_open=False),
                          help="record every n-th accepted step"),
    },
    "step": {
        "policy": Key("choice", choices=POLICIES, default="paper"),
        "tread_step": _q("s", 0.75e-3, low=0.0, high=0.1),
        "flange_step": _q("s", 0.5e-3, low=0.0, high=0.1),
        "step": _q("s", 0.5e-3, low=0.0, high=0.1, help="the fixed policy's step"),
        "initial_step": _q("s", 0.5e-3, low=0.0, high=0.1),
        "min_step": _q("s", 1.0e-5, low=0.0, high=0.1),
        "max_step": _q("s", 2.0e-3, low=0.0, high=0.1),
        "rtol": Key("number", default=1.0e-3, bounds=Bounds(0.0, 1.0, low_open=False)),
        "atol": Key("number", default=1.0e-6, bounds=Bounds(0.0, 1.0)),
        "switch_tolerance": _q("s", 1.0e-5, low=1e-9, high=1e-2, low_inclusive=True),
        "max_rejections": Key("int", default=64, bounds=Bounds(1, 10**4, low_open=False)),
    },
    "wear": {
        "coefficients": Key("string", default=DEFAULT_SET,
                            help="wear/RCF coefficient set: a built-in name or a .toml file"),
    },
})

#: The vehicle's truck designs, the profiles, the creep laws (the FMU tables' choices)
TRUCKS = SCHEMA["vehicle"]["truck"].choices
PROFILES = SCHEMA["contact"]["profile"].choices
CREEP_LAWS = SCHEMA["contact"]["creep_law"].choices

FMU_KEYS = ("path", "parameters")

#: Which step keys each policy reads (others are reported as not used).
POLICY_KEYS = {
    "paper": ("tread_step", "flange_step"),
    "coarse_tread": ("flange_step",),  # its tread step is the measured one (step_policies)
    "fixed": ("step",),
    "step_doubling": ("initial_step", "min_step", "max_step", "rtol", "atol"),
}
_COMMON_STEP = ("policy", "switch_tolerance", "max_rejections")
#: Vehicle geometry used by t_end = 'auto' (the paper's Table 1).
L_S = 23.75 * FT
B_HALF = 3.75 * FT


@dataclass(frozen=True)
class TrackSpec:
    """Track layout (SI)."""

    layout: str
    hand: str
    tangent_length_m: float
    spiral_length_m: float
    curve_length_m: float
    exit_spiral_length_m: float
    radius_m: float
    degrees: float | None
    superelevation_m: float
    contact_spacing_m: float
    rail_stiffness_N_per_m: float
    rail_damping_Ns_per_m: float


@dataclass(frozen=True)
class Scenario:
    """A validated scenario, SI throughout (see the module docstring for the file)."""

    name: str
    source: Path | None
    description: str
    track: TrackSpec
    speed_m_s: float
    speed_is_balance: bool
    truck: str
    profile: str
    friction: float
    axle_torque_Nm: float
    creep_law: str
    t_end_s: float
    #: the engine a run of this scenario uses unless the run names one (``[run] engine``;
    #: ``railcosim run --engine``, ``run_scenario(engine=...)``)
    default_engine: str
    decimation: int
    policy: str
    policy_params: Mapping[str, float]
    switch_tolerance_s: float
    max_rejections: int
    fmu_paths: Mapping[str, Path] = field(default_factory=dict)
    fmu_parameters: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)
    #: the wear and RCF coefficient set of ``[wear] coefficients`` (model.md §2.6)
    wear: CoefficientSet | None = None

    def with_updates(self, **changes: Any) -> Scenario:
        return replace(self, **changes)


# ---------------------------------------------------------------------- parsing
def _fmt(value: Any) -> str:
    return repr(value) if not isinstance(value, str) else f'"{value}"'


def parse_quantity(text: Any, unit: str) -> tuple[float | None, str | None]:
    """``(value in unit, None)`` or ``(None, problem)``."""
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        return None, f"expected a quantity with a unit, e.g. \"1 {unit}\""
    if isinstance(text, (int, float)):
        return None, f"missing unit (write e.g. \"{text} {_example_unit(unit)}\")"
    if not starts_with_number(text):  # pint reads a bare "ft" as 1 ft
        return None, (f"missing number (a unit alone is not a value; write e.g. "
                      f"\"25 {_example_unit(unit)}\")")
    u = ureg()
    try:
        q = u.Quantity(text.strip())
    except Exception as exc:
        return None, f"cannot parse as a quantity ({type(exc).__name__}: {exc})"
    if isinstance(q, (int, float)) or q.unitless:
        return None, f"missing unit (write e.g. \"{text} {_example_unit(unit)}\")"
    target = u.Unit(unit)
    if q.dimensionality != target.dimensionality:
        hint = ""
        if "[mass]" in str(q.dimensionality) and "lb" in text and "lbf" not in text:
            hint = " (pint's 'lb' is pound mass; use 'lbf' for pound force)"
        return None, (f"read as {q.magnitude:g} {q.units} ('{q.units:~}'), which has dimension "
                      f"{q.dimensionality}; expected {target.dimensionality} (convertible "
                      f"to {unit}, e.g. \"1 {_example_unit(unit)}\"){hint}")
    return float(q.to(target).magnitude), None


def _example_unit(unit: str) -> str:
    return {"m": "ft", "m/s": "ft/s", "N/m": "lbf/ft", "N*s/m": "lbf*s/ft", "N*m": "ft*lbf",
            "s": "s", "deg": "deg"}.get(unit, unit)


def _check(where: str, key: Key, value: Any, problems: list[str]) -> Any:
    if key.also and isinstance(value, str) and value.strip() in key.also:
        return value.strip()
    also = f" or {', '.join(repr(a) for a in key.also)}" if key.also else ""
    if key.kind == "quantity":
        v, err = parse_quantity(value, key.unit or "")
        if err:
            extra = f"; also allowed: {', '.join(repr(a) for a in key.also)}" if also else ""
            problems.append(f"{where} = {_fmt(value)}: {err}{extra}")
            return None
    elif key.kind in ("number", "int"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            what = "whole number" if key.kind == "int" else "number"
            problems.append(f"{where} = {_fmt(value)}: expected a {what} (dimensionless)")
            return None
        if key.kind == "int" and not float(value).is_integer():
            problems.append(f"{where} = {_fmt(value)}: expected a whole number")
            return None
        v = int(value) if key.kind == "int" else float(value)
    elif key.kind == "choice":
        if value not in key.choices:
            near = difflib.get_close_matches(str(value), key.choices, n=1)
            problems.append(f"{where} = {_fmt(value)}: allowed: {', '.join(key.choices)}"
                            + (f" (did you mean {near[0]!r}?)" if near else ""))
            return None
        return value
    else:
        if not isinstance(value, str):
            problems.append(f"{where} = {_fmt(value)}: expected a string")
            return None
        return value
    bounds = key.bounds or Bounds()
    if not bounds.contains(v):
        unit = (key.shown_unit or key.unit or "") if key.kind == "quantity" else ""
        shown = f"{v:g} {unit}" if unit else f"{v:g}"
        problems.append(f"{where} = {_fmt(value)} ({shown}): out of range; allowed: "
                        f"{bounds.text(unit)}")
        return None
    return v


def _unknown(where: str, name: str, valid: list[str]) -> str:
    near = difflib.get_close_matches(name, valid, n=1, cutoff=0.5)
    return (f"{where}: unknown key {name!r}"
            + (f"; did you mean {near[0]!r}?" if near else "")
            + f" (valid: {', '.join(valid)})")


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
    from .scenario_file import check_scenario_path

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
    names the override, not the file.
    """
    label = str(source) if source is not None else "<scenario>"
    sets = {k.strip(): v for k, v in (overridden or {}).items()}
    from_sets = 0
    problems: list[str] = []
    values: dict[str, dict[str, Any]] = {s: {} for s in SCHEMA}
    sections = [*SCHEMA, "fmu"]
    for sec, body in data.items():
        if sec == "fmu":
            continue
        if sec not in SCHEMA:
            problems.append(_unknown(label, sec, sections))
            continue
        if not isinstance(body, dict):
            problems.append(f"{label}: [{sec}] must be a table, got {_fmt(body)}")
            continue
        for key, value in body.items():
            dotted = f"{sec}.{key}"
            by_set = dotted in sets
            from_sets += by_set
            if key not in SCHEMA[sec]:
                problems.append(_unknown(f"--set {dotted}={sets[dotted]}: [{sec}]" if by_set
                                         else f"{label}: [{sec}]", key, list(SCHEMA[sec])))
                continue
            where = f"--set {dotted}" if by_set else f"{label}: {dotted}"
            n_before = len(problems)
            v = _check(where, SCHEMA[sec][key], value, problems)
            from_sets -= by_set and len(problems) == n_before
            if v is not None:
                values[sec][key] = v
    # required keys and defaults
    for sec, keys in SCHEMA.items():
        for key, spec in keys.items():
            present = isinstance(data.get(sec), dict) and key in data[sec]
            if not present:
                if spec.default is None and key in _REQUIRED.get(sec, ()):
                    problems.append(f"{label}: {sec}.{key} is required"
                                    + (f" ({spec.help})" if spec.help else
                                       f"; allowed: {', '.join(spec.choices)}"
                                       if spec.choices else ""))
                elif spec.default is not None:
                    values[sec].setdefault(key, spec.default)
    tr = values["track"]
    raw_track = data.get("track", {}) if isinstance(data.get("track"), dict) else {}
    radius = None
    if tr.get("layout", "curve") == "curve":
        has_deg, has_rad = "degrees" in raw_track, "radius" in raw_track
        if has_deg == has_rad:
            problems.append(f"{label}: track: give exactly one of track.degrees "
                            f"(e.g. \"10 deg\") and track.radius (e.g. \"575 ft\"); "
                            f"got {'both' if has_deg else 'neither'}")
        elif has_deg and "degrees" in tr:
            from railcosim.fmus.track.geometry import radius_from_degrees

            radius = radius_from_degrees(tr["degrees"])
        elif has_rad and "radius" in tr:
            radius = tr["radius"]
    else:
        radius = 1.0e6
    # step policy keys
    st = data.get("step", {}) if isinstance(data.get("step"), dict) else {}
    pol = values["step"].get("policy", "paper")
    for key in st:
        used = _COMMON_STEP + POLICY_KEYS.get(pol, ())
        if "step.policy" in sets and f"step.{key}" not in sets:
            continue  # --set step.policy replaces the file's policy and its step keys
        if key in SCHEMA["step"] and key not in used:
            src = f"--set step.{key}" if f"step.{key}" in sets else f"{label}: step.{key}"
            problems.append(f"{src} is not used by policy {pol!r} "
                            f"(its keys: {', '.join(POLICY_KEYS.get(pol, ()))})")
    # fmu overrides
    fmu_paths: dict[str, Path] = {}
    fmu_params: dict[str, dict[str, Any]] = {}
    fmu = data.get("fmu", {})
    if not isinstance(fmu, dict):
        problems.append(f"{label}: [fmu] must be a table")
        fmu = {}
    for role, body in fmu.items():
        if role not in ROLES:
            problems.append(_unknown(f"{label}: [fmu]", role, list(ROLES)))
            continue
        if not isinstance(body, dict):
            problems.append(f"{label}: [fmu.{role}] must be a table")
            continue
        for key, value in body.items():
            if key not in FMU_KEYS:
                problems.append(_unknown(f"{label}: [fmu.{role}]", key, list(FMU_KEYS)))
            elif key == "path":
                if not isinstance(value, str):
                    problems.append(f"{label}: fmu.{role}.path = {_fmt(value)}: expected a string")
                else:
                    p = Path(value)
                    if not p.is_absolute() and source is not None:
                        p = (source.parent / p) if (source.parent / p).exists() else p
                    fmu_paths[role] = p
            else:
                if not isinstance(value, dict):
                    problems.append(f"{label}: fmu.{role}.parameters must be a table")
                    continue
                params = {}
                for pname, pval in value.items():
                    params[pname] = _fmu_value(f"{label}: fmu.{role}.parameters.{pname}",
                                               pval, problems)
                fmu_params[role] = params
    speed = values["vehicle"].get("speed")
    t_end = values["run"].get("t_end")
    sp = values["track"]
    wear = _wear_set(label, source, values["wear"].get("coefficients", DEFAULT_SET), problems)
    if problems:
        where = (f"the --set override(s) of scenario {label}" if from_sets == len(problems)
                 else f"scenario {label}" + (" and its --set override(s)" if from_sets else ""))
        raise ScenarioError(f"{len(problems)} problem(s) in {where}:\n  - "
                            + "\n  - ".join(problems))
    track = TrackSpec(
        layout=sp["layout"], hand=sp["hand"], tangent_length_m=sp["tangent"],
        spiral_length_m=sp["spiral"], curve_length_m=sp["curve_length"],
        exit_spiral_length_m=sp["exit_spiral"], radius_m=float(radius),
        degrees=sp.get("degrees"), superelevation_m=sp["superelevation"],
        contact_spacing_m=sp["contact_spacing"], rail_stiffness_N_per_m=sp["rail_stiffness"],
        rail_damping_Ns_per_m=sp["rail_damping"],
    )
    from railcosim.fmus.track.geometry import TrackParameterError, layout_from_values

    try:  # the layout's rules between values, as Track.fmu checks them
        layout_from_values(binding.parameters(track))
    except TrackParameterError as exc:
        key = binding.scenario_key("track", exc.name or "") or "track"
        if key == "track.radius" and "degrees" in raw_track:
            key = "track.degrees"  # the radius resolved from the degrees given
        raise ScenarioError(f"{label}: {key}: {exc}") from exc
    is_balance = speed == "balance"
    if is_balance:
        from railcosim.fmus.track.geometry import balance_speed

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
    if t_end == "auto":
        t_end = auto_end_time(track, float(speed), values["run"]["settling"])
    policy_params = {k: values["step"][k] for k in POLICY_KEYS[pol]}
    name = values["scenario"].get("name") or (source.stem if source is not None else "scenario")
    return Scenario(
        name=name, source=source, description=values["scenario"].get("description", ""),
        track=track, speed_m_s=float(speed), speed_is_balance=is_balance,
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


def _wear_set(label: str, source: Path | None, spec: str,
              problems: list[str]) -> CoefficientSet | None:
    """The ``[wear] coefficients`` set, its problems (file and key named) appended."""
    try:
        return load_coefficients(spec, source.parent if source is not None else None)
    except CoefficientError as exc:
        problems.append(f"{label}: wear.coefficients = {_fmt(spec)}: {exc}")
        return None


_REQUIRED = {"vehicle": ("speed", "truck"), "contact": ("profile",), "run": ("t_end",)}


def _fmu_value(where: str, value: Any, problems: list[str]) -> Any:
    """An extra FMU parameter: numbers and plain strings as given; '<number> <unit>' to SI.

    Only a string that starts with a number is read as a quantity: a word such as
    ``"csv"`` or ``"psd"`` is a String parameter even where pint knows a unit of
    that name (``"csv"`` would read as centisievert·volt).
    """
    if isinstance(value, str):
        if not starts_with_number(value):
            return value
        try:
            q = ureg().Quantity(value)
        except Exception:
            return value
        if hasattr(q, "units") and not q.unitless:
            return float(q.to_base_units().magnitude)
        return value
    if isinstance(value, (bool, int, float)):
        return value
    problems.append(f"{where} = {_fmt(value)}: expected a number, a string or a quantity")
    return None


def auto_end_time(track: TrackSpec, speed: float, settling: float) -> float:
    """End time [s]: the rear wheelset reaches the body of the curve, plus ``settling``.

    The leading wheelset starts at the beginning of the entry spiral (as in the paper);
    the rear one trails it by ``2 (l_s + b)`` = 55 ft.
    """
    return (track.spiral_length_m + 2.0 * (L_S + B_HALF)) / speed + settling


def schema_keys() -> list[str]:
    """Every valid ``section.key`` (for docs and suggestions)."""
    return [f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys] + \
        [f"fmu.<role>.{k}" for k in FMU_KEYS]
