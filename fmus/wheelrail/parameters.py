"""Parameter table of WheelRail.fmu and the contact model built from its values (model.md §2).

:data:`PARAMETERS` gives each parameter's unit, default and allowed values (read
by the variable table, the scenario loader and :func:`contact_from_values`);
:func:`contact_from_values` is the pure function from parameter values to the
run-time geometry table and contact parameters, used by the slave's
``configure`` and by the in-process reference solver.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..common.parameters import Bounds, Param, check, plain
from ..common.profiles import PROFILES
from ..common.stations import N_WHEELSETS_PARAM
from .geometry_table import Materials, RuntimeTable, load_table
from .normal_problem import CREEP_LAWS, ContactParams

PARAMETERS: tuple[Param, ...] = (
    Param("profile_pair", type="String", default=PROFILES[0], choices=PROFILES,
          description="built-in geometry table bundled in resources: 'new_aar' (new AAR "
          "wheel / worn rail, two-point) or 'heumann' (Heumann wheel / worn rail); ignored "
          "when table_file is set"),
    Param("table_file", type="String", default="",
          description="path of a contact-geometry table CSV written by `railcosim "
          "contact-table` (empty: use profile_pair)"),
    Param("mu", "1", ContactParams.mu, "wheel/rail friction coefficient", bounds=Bounds(0.0, 1.0)),
    Param("creep_law", type="String", default=CREEP_LAWS[0], choices=CREEP_LAWS,
          description="creep law: 'kalker_cubic' (Kalker's linear law, cubic saturation) or "
          "'fastsim' (Kalker's simplified theory, FASTSIM)"),
    Param("young", "Pa", Materials.young, "Young's modulus of wheel and rail steel",
          bounds=Bounds(0.0)),
    Param("poisson", "1", Materials.poisson, "Poisson's ratio (the Kalker table's range)",
          bounds=Bounds(0.0, 0.5, low_open=False)),
    Param("shear", "Pa", Materials.shear, "shear modulus G_m in Kalker's coefficients",
          bounds=Bounds(0.0)),
    N_WHEELSETS_PARAM,
)


@dataclass
class ContactModel:
    """The run-time contact geometry (with its materials) and the contact parameters."""

    table: RuntimeTable
    params: ContactParams


def contact_from_values(v: Mapping[str, Any], data_dir: Path) -> ContactModel:
    """The contact model from WheelRail.fmu's parameter values.

    ``v``: every parameter of :data:`PARAMETERS` (numbers, strings or 0-d arrays);
    ``data_dir``: the folder of the built-in tables. Raises
    :class:`~..common.parameters.ParameterError` for a refused value and
    ``TableError`` for a table that cannot be read.
    """
    check(PARAMETERS, v)

    def value(name: str) -> Any:
        return plain(v[name])

    table = load_table(str(value("profile_pair")), str(value("table_file")), data_dir)
    materials = Materials(float(value("young")), float(value("poisson")),
                          float(value("shear")))
    return ContactModel(RuntimeTable.from_table(table, materials),
                        ContactParams(mu=float(value("mu")), creep_law=str(value("creep_law"))))
