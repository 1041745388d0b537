"""Parameter tables: each FMU parameter's name, unit, default and allowed values.

Each FMU folder declares one table, a tuple of :class:`Param` rows
(``track/parameters.py``, ``wheelrail/parameters.py``,
``vehicle/parameters.py``). The same rows are read by

* the FMU's variable table (:meth:`Param.var`: the parameter's row, its start
  value the default, its description ending in what is allowed);
* the FMU's ``configure`` and the in-process reference solver, through the pure
  :func:`problems` / :func:`check` (one message per bad value, naming the
  parameter, the value and what is allowed);
* the scenario loader (``orchestrator/scenario.py``), whose bound keys take the
  row's unit, default and bounds, so a scenario and an FMU refuse the same values
  with the same words (``spiral_length = -3.0 m; allowed: > 0 and <= 2000 m``).

Rules between parameters (a spiral no longer than ``pi R``, the cant angle) are
the model's, checked where the model is built from the values.

Bundled into every FMU: standard library only.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from .variables import Var, VarType


class ParameterError(ValueError):
    """A parameter value outside what its table row allows (the message names both)."""


@dataclass(frozen=True)
class Bounds:
    """An interval: ``> low`` (``>= low`` if not ``low_open``) and ``<= high``; None: open."""

    low: float | None = None
    high: float | None = None
    low_open: bool = True

    def contains(self, value: float) -> bool:
        """True for a finite ``value`` inside the interval."""
        if not math.isfinite(value):
            return False
        if self.low is not None and (value < self.low or (value == self.low and self.low_open)):
            return False
        return self.high is None or value <= self.high

    def text(self, unit: str = "") -> str:
        """``"> 0 and <= 2000 m"``: the interval as the messages write it."""
        lo = "" if self.low is None else f"{'>' if self.low_open else '>='} {self.low:g}"
        hi = "" if self.high is None else f"<= {self.high:g}"
        body = " and ".join(x for x in (lo, hi) if x) or "finite"
        return f"{body} {unit}" if unit else body


def plain(value: Any) -> Any:
    """A 0-d numpy array or numpy scalar as the Python value (the slaves store those)."""
    item = getattr(value, "item", None)
    return item() if callable(item) and getattr(value, "ndim", 0) == 0 else value


@dataclass(frozen=True)
class Param:
    """One parameter of an FMU.

    Parameters
    ----------
    name : the FMU parameter's name
    unit : FMI unit (a key of ``variables.UNIT_BASE``; Real only)
    default : the start value
    description : meaning, and the equation in docs/model.md
    type : FMI type
    bounds : allowed interval of a Real or Integer (None: any finite value)
    choices : allowed values of a String or Integer (empty: any)
    off : a value outside ``bounds`` that means "not used" (``curve_radius = 0``),
        with ``off_meaning`` saying what then applies
    quantity : the unit the value is written in when the FMI unit says less
        (``"deg"`` for degrees of curvature, FMI unit ``"1"``)
    why : reason appended to what is allowed (``"structural size of this build"``)
    """

    name: str
    unit: str = "1"
    default: float | int | bool | str = 0.0
    description: str = ""
    type: VarType = "Real"
    bounds: Bounds | None = None
    choices: tuple[Any, ...] = ()
    off: float | None = None
    off_meaning: str = ""
    quantity: str = ""
    why: str = ""

    @property
    def display_unit(self) -> str:
        """The unit written after a value in messages ("" for dimensionless)."""
        if self.quantity:
            return self.quantity
        return self.unit if self.type == "Real" and self.unit != "1" else ""

    def allowed(self) -> str:
        """What the row allows, as the messages write it (without ``allowed:``)."""
        if self.choices:
            text = ", ".join(str(c) for c in self.choices)
        elif self.type in ("Real", "Integer"):
            text = (self.bounds or Bounds()).text(self.display_unit)
            if self.off is not None:
                text += f", or {self.off:g} ({self.off_meaning})"
        elif self.type == "Boolean":
            text = "true or false"
        else:
            text = "any text"
        return f"{text} ({self.why})" if self.why else text

    def accepts(self, value: Any) -> bool:
        """True if ``value`` is allowed (``off`` included)."""
        value = plain(value)
        if self.type == "String":
            return isinstance(value, str) and (not self.choices or value in self.choices)
        if self.type == "Boolean":
            return isinstance(value, bool)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        if self.type == "Integer" and not float(value).is_integer():
            return False
        if self.choices:
            return value in self.choices
        if self.off is not None and value == self.off:
            return True
        return (self.bounds or Bounds()).contains(float(value))

    def shown(self, value: Any) -> str:
        """``spiral_length = -3.0 m``: the name and the value as received."""
        value = plain(value)
        unit = f" {self.display_unit}" if self.display_unit else ""
        if self.type == "Real" and isinstance(value, (int, float)) and not isinstance(value,
                                                                                        bool):
            return f"{self.name} = {float(value)!r}{unit}"
        return f"{self.name} = {value!r}"

    def problem(self, value: Any) -> str | None:
        """None if ``value`` is allowed, else ``"<name> = <value> <unit>; allowed: ..."``."""
        if self.accepts(value):
            return None
        return f"{self.shown(value)}; allowed: {self.allowed()}"

    def var(self) -> Var:
        """The row of the FMU's variable table (the description ends in what is allowed)."""
        ranged = self.type in ("Real", "Integer") and (self.bounds is not None or self.off
                                                       is not None)
        described = (f"{self.description}; allowed: {self.allowed()}" if ranged
                     else self.description)
        return Var(self.name, "parameter", self.unit if self.type == "Real" else "1",
                   self.default, described, type=self.type)


def rows(table: Iterable[Param]) -> dict[str, Param]:
    """The table by parameter name."""
    return {p.name: p for p in table}


def defaults(table: Iterable[Param]) -> dict[str, Any]:
    """Every parameter's default value."""
    return {p.name: p.default for p in table}


def problems(table: Iterable[Param], values: Mapping[str, Any]) -> list[str]:
    """One message per value of ``values`` that its row refuses (names not in the
    table are not checked here)."""
    out = []
    for p in table:
        if p.name in values:
            msg = p.problem(values[p.name])
            if msg is not None:
                out.append(msg)
    return out


def check(table: Iterable[Param], values: Mapping[str, Any]) -> None:
    """Raise :class:`ParameterError` listing every refused value (see :func:`problems`)."""
    found = problems(table, values)
    if found:
        raise ParameterError("; ".join(found))
