"""Vehicle parameter sets: typed schema, unit conversion to SI, validation (model.md §3.1).

A parameter set is a TOML file with one table per group; every entry is an inline
table ``{ value = ..., unit = "...", source = "..." }`` (optionally ``note``).
Units are converted to SI with the one unit table, ``common/units.py``
(:data:`~..common.units.UNITS`, read as pint reads it, with Table 1's ``lb`` for
pound-force where the key is a force, stiffness, damping or torque); a unit of
the wrong dimension or not in the table is an error, as are unknown keys,
missing keys and non-physical values. Every message names the file, the key,
the value received and what is allowed.

Weights (``W_w``, ``W_T``, ``W_c``, printed in lb) are converted to masses with
standard gravity, ``m = W / g0`` (model.md §0).

Only the standard library is used (the module is bundled into Vehicle.fmu).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from ..common.profiles import PROFILES
from ..common.units import G0, TABLE1_POUND_FORCE, UNITS, Unit

#: The study's three truck designs (docs/model.md §3.1)
TRUCK_DESIGNS = ("conventional", "self_steered", "forced_steered")


def unit_of(text: Any, dimension: str) -> Unit | None:
    """The unit ``text`` names for a value of ``dimension``, or None.

    A spelling of :data:`UNITS` of that dimension, or one of Table 1's pound-force
    spellings (``"lb/ft"`` for ``"lbf/ft"``, :data:`TABLE1_POUND_FORCE`).
    """
    if not isinstance(text, str):
        return None
    for spelling in (text, TABLE1_POUND_FORCE.get(text)):
        unit = UNITS.get(spelling) if spelling is not None else None
        if unit is not None and unit.dimension == dimension:
            return unit
    return None


def units_of(dimension: str) -> list[str]:
    """Every spelling accepted for a value of ``dimension``."""
    return [u for u in (*UNITS, *TABLE1_POUND_FORCE) if unit_of(u, dimension) is not None]


def si_spelling(dimension: str) -> str:
    """The spelling of the SI unit of ``dimension`` (factor 1) in :data:`UNITS`."""
    return next(u for u, unit in UNITS.items()
                if unit.dimension == dimension and unit.factor == 1.0)


class VehicleParameterError(ValueError):
    """A vehicle parameter file or override is invalid (names file, key, value, allowed)."""


@dataclass(frozen=True)
class _Key:
    group: str
    dimension: str
    lo: float  # allowed range lo <= value <= hi (strict lower bound if lo_open)
    hi: float = math.inf
    lo_open: bool = False
    required: bool = True
    is_list: bool = False
    used: bool = True  # False: kept for completeness of Table 1, not used by the model


_POS = dict(lo=0.0, lo_open=True)
_NONNEG = dict(lo=0.0)

#: The schema: key -> group, dimension, allowed range. Keys mirror Table 1 names.
SCHEMA: dict[str, _Key] = {
    # geometry
    "r_o": _Key("geometry", "length", **_POS),
    "a": _Key("geometry", "length", **_POS),
    "b": _Key("geometry", "length", **_POS),
    "d_p": _Key("geometry", "length", **_POS),
    "h_cs": _Key("geometry", "length", **_NONNEG),
    "h_ts": _Key("geometry", "length", **_NONNEG),
    "h_tp": _Key("geometry", "length", **_NONNEG),
    "h_c": _Key("geometry", "length", **_NONNEG, required=False, used=False),
    "l_s": _Key("geometry", "length", **_POS),
    "d_s": _Key("geometry", "length", **_POS),
    # mass
    "W_w": _Key("mass", "force", **_POS),
    "I_wy": _Key("mass", "inertia", **_POS),
    "I_wz": _Key("mass", "inertia", **_POS),
    "W_T": _Key("mass", "force", **_POS),
    "I_Tx": _Key("mass", "inertia", **_POS, required=False, used=False),
    "I_Tz": _Key("mass", "inertia", **_POS),
    "W_c": _Key("mass", "force", **_POS),
    "I_cx": _Key("mass", "inertia", **_POS),
    "I_cz": _Key("mass", "inertia", **_POS),
    # primary suspension (per axlebox, two per wheelset)
    "k_px": _Key("suspension", "stiffness", **_POS),
    "c_px": _Key("suspension", "damping", **_NONNEG),
    "k_py": _Key("suspension", "stiffness", **_POS),
    "c_py": _Key("suspension", "damping", **_NONNEG),
    "k_pz": _Key("suspension", "stiffness", **_POS, required=False, used=False),
    "c_pz": _Key("suspension", "damping", **_NONNEG, required=False, used=False),
    # interaxle (per truck)
    "k_b2": _Key("suspension", "rot_stiffness", **_NONNEG),
    "k_s2": _Key("suspension", "stiffness", **_NONNEG),
    # secondary suspension (per side, two per truck) and centre-plate yaw damper
    "k_sy": _Key("suspension", "stiffness", **_NONNEG),
    "c_sy": _Key("suspension", "damping", **_NONNEG),
    "k_sz": _Key("suspension", "stiffness", **_POS),
    "c_sz": _Key("suspension", "damping", **_NONNEG),
    "c_o": _Key("suspension", "rot_damping", **_NONNEG),
    "T_o": _Key("suspension", "torque", **_NONNEG),
    # primary hardening (model.md V-4): breakpoints of the spring deflection and the
    # slope beyond each breakpoint as a multiple of the base stiffness
    "px_breakpoints": _Key("hardening", "length", **_POS, is_list=True),
    "px_slope_ratios": _Key("hardening", "dimensionless", lo=1.0, is_list=True),
    "py_breakpoints": _Key("hardening", "length", **_POS, is_list=True),
    "py_slope_ratios": _Key("hardening", "dimensionless", lo=1.0, is_list=True),
    # forced steering (model.md V-9): gain G; default the kinematic b/l_s
    "G": _Key("steering", "dimensionless", lo=0.0, required=False),
}

#: Relative tolerance of the steering gain G against the kinematic b/l_s.
G_TOLERANCE = 0.01


@dataclass(frozen=True)
class VehicleParams:
    """One vehicle parameter set in SI units (model.md §3.1, Table 1).

    Lengths [m], masses [kg], inertias [kg.m2], stiffnesses [N/m] or [N.m/rad],
    dampings [N.s/m] or [N.m.s/rad], torque [N.m]. Primary stiffness and damping
    are per axlebox spring (two per wheelset, at +/- d_p); secondary lateral and
    vertical ones per side (two per truck, vertical at +/- d_s); ``c_o``, ``T_o``,
    ``k_b2``, ``k_s2`` per truck.
    """

    truck_design: str
    profile: str
    r_o: float
    a: float
    b: float
    d_p: float
    h_cs: float
    h_ts: float
    h_tp: float
    l_s: float
    d_s: float
    m_w: float
    I_wy: float
    I_wz: float
    m_T: float
    I_Tz: float
    m_c: float
    I_cx: float
    I_cz: float
    k_px: float
    c_px: float
    k_py: float
    c_py: float
    k_b2: float
    k_s2: float
    k_sy: float
    c_sy: float
    k_sz: float
    c_sz: float
    c_o: float
    T_o: float
    G: float
    px_breakpoints: tuple[float, ...] = ()
    px_slope_ratios: tuple[float, ...] = ()
    py_breakpoints: tuple[float, ...] = ()
    py_slope_ratios: tuple[float, ...] = ()
    source: str = ""

    @property
    def forced(self) -> bool:
        """True for the forced-steered truck (steering offsets active, model.md V-9)."""
        return self.truck_design == "forced_steered"

    @property
    def z_T(self) -> float:
        """Height of the truck centre of mass above the rail plane [m] (model.md V-14)."""
        return self.r_o + self.h_tp

    @property
    def z_s(self) -> float:
        """Height of the secondary suspension above the rail plane [m] (model.md V-14)."""
        return self.r_o + self.h_tp + self.h_ts

    @property
    def z_c(self) -> float:
        """Height of the carbody centre of mass above the rail plane [m] (model.md V-14)."""
        return self.z_s + self.h_cs

    def with_values(self, **si_values: Any) -> VehicleParams:
        """A copy with some fields replaced (SI values; no validation, for tests)."""
        return replace(self, **si_values)


_FIELD_OF_WEIGHT = {"W_w": "m_w", "W_T": "m_T", "W_c": "m_c"}


def _check_value(where: str, key: str, raw: Any, unit: Any) -> float | tuple[float, ...]:
    spec = SCHEMA[key]
    allowed_units = ", ".join(units_of(spec.dimension))
    known = unit_of(unit, spec.dimension)
    if known is None:
        other = UNITS.get(TABLE1_POUND_FORCE.get(unit, unit)) if isinstance(unit, str) else None
        if other is None:
            raise VehicleParameterError(
                f"{where}: {key}.unit = {unit!r} is not a known unit; allowed for {key} "
                f"({spec.dimension}): {allowed_units}"
            )
        raise VehicleParameterError(
            f"{where}: {key}.unit = {unit!r} is a {other.dimension}; {key} needs a "
            f"{spec.dimension} (allowed: {allowed_units})"
        )
    factor = known.factor
    values = raw if spec.is_list else [raw]
    if spec.is_list and not isinstance(raw, list):
        raise VehicleParameterError(f"{where}: {key}.value = {raw!r}; allowed: a list of numbers")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise VehicleParameterError(
                f"{where}: {key}.value = {v!r}; allowed: a finite number"
            )
        lo_ok = v > spec.lo if spec.lo_open else v >= spec.lo
        if not (lo_ok and v <= spec.hi):
            op = ">" if spec.lo_open else ">="
            hi = "" if math.isinf(spec.hi) else f" and <= {spec.hi}"
            raise VehicleParameterError(
                f"{where}: {key} = {v!r} {unit}; allowed: {op} {spec.lo}{hi} {unit}"
            )
        out.append(float(v) * factor)
    return tuple(out) if spec.is_list else out[0]


def parse_override(text: str) -> dict[str, tuple[Any, str]]:
    """Parse ``"k_px = 1.2e5 lb/ft; T_o = 0 ft*lb"`` into ``{key: (value, unit)}``.

    Lists are written in brackets: ``"py_breakpoints = [0.5, 1.0] in"``.
    """
    out: dict[str, tuple[Any, str]] = {}
    for item in (p.strip() for p in text.split(";")):
        if not item:
            continue
        if "=" not in item:
            raise VehicleParameterError(
                f"override {item!r}: allowed form 'key = value unit' (e.g. 'k_px = 1.2e5 lb/ft')"
            )
        key, rhs = (s.strip() for s in item.split("=", 1))
        if rhs.startswith("["):
            close = rhs.find("]")
            if close < 0:
                raise VehicleParameterError(f"override {item!r}: missing ']'")
            body, unit = rhs[1:close], rhs[close + 1:].strip()
            try:
                value: Any = [float(x) for x in body.split(",") if x.strip()]
            except ValueError as exc:
                raise VehicleParameterError(f"override {item!r}: {exc}") from exc
        else:
            parts = rhs.split(None, 1)
            try:
                value = float(parts[0])
            except (ValueError, IndexError) as exc:
                raise VehicleParameterError(
                    f"override {item!r}: value {rhs!r} is not a number followed by a unit"
                ) from exc
            unit = parts[1].strip() if len(parts) > 1 else ""
        out[key] = (value, unit)
    return out


def load_params(
    path: str | Path,
    overrides: dict[str, tuple[Any, str]] | None = None,
    *,
    allow_gain_override: bool = False,
) -> VehicleParams:
    """Load, convert and validate one parameter file (model.md §3.1).

    Parameters
    ----------
    path : TOML parameter file
    overrides : ``{key: (value, unit)}`` replacing file entries (units converted the same way)
    allow_gain_override : accept a steering gain G that differs from b/l_s by more
        than :data:`G_TOLERANCE`

    Raises
    ------
    VehicleParameterError
        naming the file, key, value and the allowed range or choices.
    """
    path = Path(path)
    where = path.name
    try:
        with path.open("rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError as exc:
        raise VehicleParameterError(f"{path}: parameter file not found") from exc
    except tomllib.TOMLDecodeError as exc:
        raise VehicleParameterError(f"{where}: not valid TOML: {exc}") from exc
    return params_from_dict(doc, where, overrides, allow_gain_override=allow_gain_override)


def _design_gain(si: dict[str, Any], entries: dict[str, tuple[Any, str]], design: str,
                 where: str, allow_gain_override: bool) -> float:
    """The truck-design rules (model.md §3.1); returns the steering gain G."""
    if design == "conventional":
        for key in ("k_b2", "k_s2"):
            if si[key] != 0.0:
                raise VehicleParameterError(
                    f"{where}: {key} = {entries[key][0]!r} {entries[key][1]} for a conventional "
                    "truck; allowed: 0 (no interaxle coupling)"
                )
    else:
        for key in ("k_b2", "k_s2"):
            if si[key] <= 0.0:
                raise VehicleParameterError(
                    f"{where}: {key} = {entries[key][0]!r} {entries[key][1]} for a {design} "
                    "truck; allowed: > 0 (interaxle coupling)"
                )
    g_kin = si["b"] / si["l_s"]
    if design == "forced_steered":
        g = si.get("G", g_kin)
        if abs(g / g_kin - 1.0) > G_TOLERANCE and not allow_gain_override:
            raise VehicleParameterError(
                f"{where}: G = {g!r}; allowed: within {G_TOLERANCE:.0%} of the kinematic gain "
                f"b/l_s = {g_kin:.6g} (or set allow_gain_override)"
            )
    else:
        if "G" in si:
            raise VehicleParameterError(
                f"{where}: steering.G given for a {design} truck; allowed: only for "
                "forced_steered"
            )
        g = 0.0
    return g


def params_from_dict(
    doc: dict[str, Any],
    where: str,
    overrides: dict[str, tuple[Any, str]] | None = None,
    *,
    allow_gain_override: bool = False,
) -> VehicleParams:
    """Validate a parsed parameter document (see :func:`load_params`)."""
    meta = doc.get("meta")
    if not isinstance(meta, dict):
        raise VehicleParameterError(f"{where}: missing table [meta] (truck_design, profile)")
    design = meta.get("truck_design")
    if design not in TRUCK_DESIGNS:
        raise VehicleParameterError(
            f"{where}: meta.truck_design = {design!r}; allowed: {', '.join(TRUCK_DESIGNS)}"
        )
    profile = meta.get("profile")
    if profile not in PROFILES:
        raise VehicleParameterError(
            f"{where}: meta.profile = {profile!r}; allowed: {', '.join(PROFILES)}"
        )
    unknown_meta = set(meta) - {"truck_design", "profile", "source", "note"}
    if unknown_meta:
        raise VehicleParameterError(
            f"{where}: unknown key(s) in [meta]: {', '.join(sorted(unknown_meta))}; "
            "allowed: truck_design, profile, source, note"
        )
    groups = {k.group for k in SCHEMA.values()}
    entries: dict[str, tuple[Any, str]] = {}
    for group, table in doc.items():
        if group == "meta":
            continue
        if group not in groups or not isinstance(table, dict):
            raise VehicleParameterError(
                f"{where}: unknown table [{group}]; allowed: meta, {', '.join(sorted(groups))}"
            )
        for key, entry in table.items():
            spec = SCHEMA.get(key)
            if spec is None or spec.group != group:
                allowed = sorted(k for k, s in SCHEMA.items() if s.group == group)
                raise VehicleParameterError(
                    f"{where}: unknown key {group}.{key}; allowed in [{group}]: "
                    f"{', '.join(allowed)}"
                )
            if not isinstance(entry, dict) or "value" not in entry or "unit" not in entry:
                raise VehicleParameterError(
                    f"{where}: {group}.{key} = {entry!r}; allowed: "
                    "{ value = ..., unit = \"...\", source = \"...\" }"
                )
            extra = set(entry) - {"value", "unit", "source", "note"}
            if extra:
                raise VehicleParameterError(
                    f"{where}: {group}.{key} has unknown field(s) {', '.join(sorted(extra))}; "
                    "allowed: value, unit, source, note"
                )
            if "source" not in entry:
                raise VehicleParameterError(f"{where}: {group}.{key} has no source")
            entries[key] = (entry["value"], entry["unit"])
    for key, val in (overrides or {}).items():
        if key not in SCHEMA:
            raise VehicleParameterError(
                f"override: unknown key {key!r}; allowed: {', '.join(SCHEMA)}"
            )
        entries[key] = val
    si: dict[str, Any] = {}
    for key, spec in SCHEMA.items():
        if key not in entries:
            if spec.required and not spec.is_list:
                raise VehicleParameterError(
                    f"{where}: missing key [{spec.group}].{key} ({spec.dimension})"
                )
            continue
        src = "override" if overrides and key in overrides else where
        si[key] = _check_value(src, key, *entries[key])
    # list pairs must match
    for pre in ("px", "py"):
        bps, ratios = si.get(f"{pre}_breakpoints", ()), si.get(f"{pre}_slope_ratios", ())
        if len(bps) != len(ratios):
            raise VehicleParameterError(
                f"{where}: {pre}_breakpoints has {len(bps)} values, {pre}_slope_ratios "
                f"{len(ratios)}; allowed: the same number"
            )
        if any(b2 <= b1 for b1, b2 in zip(bps, bps[1:], strict=False)):
            raise VehicleParameterError(
                f"{where}: {pre}_breakpoints = {list(bps)} m; allowed: strictly increasing"
            )
    g = _design_gain(si, entries, design, where, allow_gain_override)
    kwargs: dict[str, Any] = {}
    names = {f.name for f in fields(VehicleParams)}
    for key, val in si.items():
        name = _FIELD_OF_WEIGHT.get(key, key)
        if key in _FIELD_OF_WEIGHT:
            val = val / G0
        if name in names:
            kwargs[name] = val
    kwargs["G"] = g
    return VehicleParams(truck_design=design, profile=profile,
                         source=str(meta.get("source", where)), **kwargs)


def params_dir() -> Path:
    """Folder of the six built-in parameter sets."""
    return Path(__file__).resolve().parent / "params"


def builtin_params_path(truck_design: str, profile: str) -> Path:
    """Path of the built-in set for a design and profile; error listing the valid ones."""
    if truck_design not in TRUCK_DESIGNS:
        raise VehicleParameterError(
            f"truck_design = {truck_design!r}; allowed: {', '.join(TRUCK_DESIGNS)}"
        )
    if profile not in PROFILES:
        raise VehicleParameterError(f"profile = {profile!r}; allowed: {', '.join(PROFILES)}")
    return params_dir() / f"{truck_design}_{profile}.toml"


def _read_builtin() -> dict[str, str]:
    folder = params_dir()
    return {f.name: f.read_text() for f in sorted(folder.glob("*.toml"))} if folder.is_dir() \
        else {}


#: The six built-in sets, read once at import: FMUs loaded in one process share this
#: module, and the folder it was first imported from may be gone (unzipped FMUs).
_BUILTIN: dict[str, str] = _read_builtin()


def load_design(
    truck_design: str,
    profile: str,
    overrides: dict[str, tuple[Any, str]] | None = None,
    *,
    allow_gain_override: bool = False,
) -> VehicleParams:
    """Load the built-in parameter set (Table 1) for a truck design and profile."""
    name = builtin_params_path(truck_design, profile).name
    text = _BUILTIN.get(name)
    if text is None:
        raise VehicleParameterError(f"{name}: built-in parameter set missing from the package")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise VehicleParameterError(f"{name}: not valid TOML: {exc}") from exc
    return params_from_dict(doc, name, overrides, allow_gain_override=allow_gain_override)
