"""Unit and description of every time-series column, from the FMUs' modelDescriptions.

A recorded column is ``role.row`` or ``role.row[i]`` (:class:`~.observers.Recorder`);
its unit and description are those the FMU declares for that variable, so the
results say exactly what the FMU promised (docs/interfaces.md). Integer and
Boolean variables carry no unit in FMI 2.0; they are counts or flags: ``"1"``.
The time columns are the master's own.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fmpy import read_model_description

#: (unit, description) of a column.
ColumnInfo = tuple[str, str]

TIME_COLUMNS: dict[str, ColumnInfo] = {
    "t_s": ("s", "simulated time of the sample"),
    "h_s": ("s", "length of the co-simulation step that ended at t_s (0 at the start)"),
}
DIMENSIONLESS = "1"


def fmu_columns(role: str, model_description: Any) -> dict[str, ColumnInfo]:
    """``role.name`` (FMI scalar names keep their ``[i]``) -> (unit, description)."""
    out = {}
    for var in model_description.modelVariables:
        unit = getattr(var, "unit", None) or DIMENSIONLESS
        out[f"{role}.{var.name}"] = (unit, var.description or "")
    return out


def system_columns(fmu_paths: Mapping[str, Path]) -> dict[str, ColumnInfo]:
    """The column table of every FMU of a system (role -> FMU file), time columns first."""
    out = dict(TIME_COLUMNS)
    for role, path in fmu_paths.items():
        try:
            md = read_model_description(str(path), validate=False)
        except Exception:  # a missing FMU has no columns to describe
            continue
        out.update(fmu_columns(role, md))
    return out
