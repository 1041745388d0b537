"""FMU variable tables: the single source for registration, modelDescription and docs.

Each FMU declares one tuple of :class:`Var` (its *variable table*). A `Var` with
``size`` expands to FMI structured names ``name[1] ... name[size]``; the slave
stores it as one numpy array, so the model code works on vectors.

The same table is read by

* the slave (``slave_base.ModelSlave``) to register the variables, in table order,
  so value references are ``0, 1, 2, ...`` in expansion order;
* the build (``railcosim.fmus.buildtools.model_description``) to write units, descriptions,
  ``ModelStructure/Outputs`` dependencies and ``InitialUnknowns``;
* the orchestrator's interface check and the generator of ``docs/interfaces.md``.

This module is bundled into every FMU; it must import nothing outside numpy and
the standard library.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Literal

Causality = Literal["parameter", "input", "output", "local"]
Variability = Literal["fixed", "tunable", "discrete", "continuous"]
VarType = Literal["Real", "Integer", "Boolean", "String"]

#: Units used by railcosim FMUs, with their SI base-unit exponents
#: (kg, m, s, A, K, mol, cd, rad) for ``UnitDefinitions``.
UNIT_BASE: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "1/m": {"m": -1},
    "1/m2": {"m": -2},
    "m2": {"m": 2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "rad/m": {"rad": 1, "m": -1},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "J/m": {"kg": 1, "m": 1, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2},
}


@dataclass(frozen=True)
class Var:
    """One row of a variable table.

    Parameters
    ----------
    name : base name; with ``size`` the FMI names are ``name[1]..name[size]``
    causality, variability, type : as in FMI 2.0
    unit : a key of :data:`UNIT_BASE` (Real only; ``"1"`` for dimensionless)
    start : start value (scalar, or one value per element)
    description : meaning, sign convention, and the equation in docs/model.md
    size : ``None`` for a scalar
    depends_on : outputs only: names (base names) of the inputs this output
        depends on at the same instant (direct feedthrough). ``()`` means no
        direct dependency (the output is a function of the state only).
    """

    name: str
    causality: Causality
    unit: str = "1"
    start: float | int | bool | str | tuple = 0.0
    description: str = ""
    size: int | None = None
    type: VarType = "Real"
    variability: Variability | None = None
    depends_on: tuple[str, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if self.type == "Real" and self.unit not in UNIT_BASE:
            raise ValueError(
                f"variable {self.name!r}: unit {self.unit!r} is not in UNIT_BASE "
                f"(allowed: {', '.join(sorted(UNIT_BASE))})"
            )
        if self.size is not None and self.size < 1:
            raise ValueError(f"variable {self.name!r}: size {self.size} must be >= 1")
        if isinstance(self.start, tuple) and len(self.start) != (self.size or 1):
            raise ValueError(
                f"variable {self.name!r}: {len(self.start)} start values for size {self.size}"
            )

    @property
    def fmi_variability(self) -> Variability:
        """FMI variability: explicit, else fixed for parameters, continuous for Reals."""
        if self.variability is not None:
            return self.variability
        if self.causality == "parameter":
            return "fixed"
        return "continuous" if self.type == "Real" else "discrete"

    def fmi_names(self) -> list[str]:
        """The scalar FMI names this row expands to."""
        if self.size is None:
            return [self.name]
        return [f"{self.name}[{i}]" for i in range(1, self.size + 1)]

    def start_values(self) -> list:
        """One start value per scalar element."""
        n = self.size or 1
        if isinstance(self.start, tuple):
            return list(self.start)
        return [self.start] * n


@dataclass(frozen=True)
class ScalarView:
    """One scalar FMI variable of a table row."""

    var: Var
    fmi_name: str
    index: int | None  # element index into the row's array (None for a scalar)
    value_reference: int


def expand(table: Iterable[Var]) -> Iterator[ScalarView]:
    """Scalar variables of a table in registration order (value reference = position)."""
    vr = 0
    for var in table:
        names = var.fmi_names()
        for k, name in enumerate(names):
            yield ScalarView(var, name, None if var.size is None else k, vr)
            vr += 1


def check_table(table: Iterable[Var]) -> None:
    """Raise ValueError for duplicate names or dependencies on unknown inputs."""
    rows = list(table)
    seen: set[str] = set()
    for var in rows:
        if var.name in seen:
            raise ValueError(f"variable table: duplicate name {var.name!r}")
        seen.add(var.name)
    inputs = {v.name for v in rows if v.causality == "input"}
    for var in rows:
        if var.depends_on and var.causality != "output":
            raise ValueError(f"variable {var.name!r}: depends_on is for outputs only")
        unknown = set(var.depends_on) - inputs
        if unknown:
            raise ValueError(
                f"variable {var.name!r}: depends_on names unknown inputs {sorted(unknown)}"
            )
