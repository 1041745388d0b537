"""One scenario value read against its schema key: quantities with units (pint), numbers,
choices and strings, each problem as one line naming where, the value and what is
allowed (:func:`check_value`); the unknown-key line with the nearest valid key;
the extra FMU parameters of ``[fmu.<role>] parameters``.
"""

from __future__ import annotations

import difflib
from typing import Any

import pint

from railcosim.fmus.common.parameters import Bounds
from railcosim.fmus.common.units import starts_with_number

from .scenario_schema import Key

_UREG = None


def ureg():
    """The shared pint registry (created on first use: building it takes a while)."""
    global _UREG
    if _UREG is None:
        _UREG = pint.UnitRegistry()
    return _UREG


def fmt_value(value: Any) -> str:
    """``value`` as the scenario file writes it (strings in double quotes)."""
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


def check_value(where: str, key: Key, value: Any, problems: list[str]) -> Any:
    """``value`` read against ``key`` (SI), or None with its problem appended."""
    if key.also and isinstance(value, str) and value.strip() in key.also:
        return value.strip()
    also = f" or {', '.join(repr(a) for a in key.also)}" if key.also else ""
    if key.kind == "quantity":
        v, err = parse_quantity(value, key.unit or "")
        if err:
            extra = f"; also allowed: {', '.join(repr(a) for a in key.also)}" if also else ""
            problems.append(f"{where} = {fmt_value(value)}: {err}{extra}")
            return None
    elif key.kind in ("number", "int"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            what = "whole number" if key.kind == "int" else "number"
            problems.append(f"{where} = {fmt_value(value)}: expected a {what} (dimensionless)")
            return None
        if key.kind == "int" and not float(value).is_integer():
            problems.append(f"{where} = {fmt_value(value)}: expected a whole number")
            return None
        v = int(value) if key.kind == "int" else float(value)
    elif key.kind == "choice":
        if value not in key.choices:
            near = difflib.get_close_matches(str(value), key.choices, n=1)
            problems.append(f"{where} = {fmt_value(value)}: allowed: {', '.join(key.choices)}"
                            + (f" (did you mean {near[0]!r}?)" if near else ""))
            return None
        return value
    else:
        if not isinstance(value, str):
            problems.append(f"{where} = {fmt_value(value)}: expected a string")
            return None
        return value
    bounds = key.bounds or Bounds()
    if not bounds.contains(v):
        unit = (key.shown_unit or key.unit or "") if key.kind == "quantity" else ""
        shown = f"{v:g} {unit}" if unit else f"{v:g}"
        problems.append(f"{where} = {fmt_value(value)} ({shown}): out of range; allowed: "
                        f"{bounds.text(unit)}")
        return None
    return v


def unknown_key(where: str, name: str, valid: list[str]) -> str:
    """The problem line of an unknown key ``name``, with the nearest of ``valid``."""
    near = difflib.get_close_matches(name, valid, n=1, cutoff=0.5)
    return (f"{where}: unknown key {name!r}"
            + (f"; did you mean {near[0]!r}?" if near else "")
            + f" (valid: {', '.join(valid)})")


def fmu_value(where: str, value: Any, problems: list[str]) -> Any:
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
    problems.append(f"{where} = {fmt_value(value)}: expected a number, a string or a quantity")
    return None
