"""The study's US customary units in SI, and the one table of unit spellings.

The source study prints its data in ft, in, lb (pound-force), slug and s
(docs/model.md §0, §3.1). Everything inside railcosim is SI; these constants
are the only conversion factors, exact by definition (NIST SP 811):

* :data:`FT`, :data:`IN`: international foot and inch;
* :data:`LB`: the avoirdupois pound (a mass) and :data:`LBF` = ``LB * G0``, the
  pound-force;
* :data:`SLUG` = ``LBF / FT`` (the mass one pound-force accelerates at 1 ft/s²);
* :data:`G0`: standard gravity, which also turns the study's weights into
  masses (``m = W / G0``, docs/model.md §0);
* :data:`MPH`: mile per hour.

:data:`UNITS` maps a unit spelling to its factor to SI and its dimension, for
text that carries its unit (the vehicle parameter sets, docs/model.md §3.1).
Every spelling reads as pint (the scenario loader's unit library) reads it:
``lbf`` is the pound-force and ``lb`` the pound *mass*. The study's Table 1
prints pound-force as ``lb``; :data:`TABLE1_POUND_FORCE` lists those spellings
(``"lb/ft"`` for ``"lbf/ft"`` ...), which the vehicle parameter sets accept as
pound-force where the key is a force, stiffness, damping or torque.

Bundled into every FMU: standard library only.
"""

from __future__ import annotations

import re
from types import MappingProxyType
from typing import NamedTuple

FT = 0.3048  #: international foot [m]
IN = 0.0254  #: inch [m]
LB = 0.45359237  #: avoirdupois pound, a mass [kg]
G0 = 9.80665  #: standard gravity [m/s^2]
LBF = 4.4482216152605  #: pound-force [N] (= LB * G0)
SLUG = 14.593902937206364  #: slug [kg] (= LBF / FT)
MPH = 0.44704  #: mile per hour [m/s]


class Unit(NamedTuple):
    """A unit spelling's factor to SI and the dimension it measures."""

    factor: float
    dimension: str


#: spelling -> (factor to SI, dimension); each spelling reads as pint reads it
UNITS: MappingProxyType[str, Unit] = MappingProxyType({
    "-": Unit(1.0, "dimensionless"),
    "m": Unit(1.0, "length"),
    "mm": Unit(1.0e-3, "length"),
    "ft": Unit(FT, "length"),
    "in": Unit(IN, "length"),
    "N": Unit(1.0, "force"),
    "kN": Unit(1.0e3, "force"),
    "lbf": Unit(LBF, "force"),
    "kg": Unit(1.0, "mass"),
    "lb": Unit(LB, "mass"),
    "slug": Unit(SLUG, "mass"),
    "kg*m^2": Unit(1.0, "inertia"),
    "slug*ft^2": Unit(SLUG * FT**2, "inertia"),
    "N/m": Unit(1.0, "stiffness"),
    "lbf/ft": Unit(LBF / FT, "stiffness"),
    "lbf/in": Unit(LBF / IN, "stiffness"),
    "N*s/m": Unit(1.0, "damping"),
    "lbf*s/ft": Unit(LBF / FT, "damping"),
    "N*m/rad": Unit(1.0, "rot_stiffness"),
    "ft*lbf/rad": Unit(LBF * FT, "rot_stiffness"),
    "N*m*s/rad": Unit(1.0, "rot_damping"),
    "ft*lbf*s/rad": Unit(LBF * FT, "rot_damping"),
    "N*m": Unit(1.0, "torque"),
    "ft*lbf": Unit(LBF * FT, "torque"),
})

#: Table 1's spellings with ``lb`` for pound-force -> the :data:`UNITS` spelling they mean
TABLE1_POUND_FORCE: MappingProxyType[str, str] = MappingProxyType({
    "lb": "lbf",
    "lb/ft": "lbf/ft",
    "lb/in": "lbf/in",
    "lb*s/ft": "lbf*s/ft",
    "ft*lb/rad": "ft*lbf/rad",
    "ft*lb*s/rad": "ft*lbf*s/rad",
    "ft*lb": "ft*lbf",
})


def starts_with_number(text: str) -> bool:
    """Whether ``text`` begins with a number: how every quantity is written, ``"25 ft"``.

    A unit alone is not a value: pint reads ``"ft"`` as 1 ft, and the scenario loader
    refuses it as it refuses a number without its unit (docs/orchestrator.md).
    """
    return _NUMBER_FIRST.match(text) is not None


_NUMBER_FIRST = re.compile(r"^\s*[-+]?(?:[0-9]|\.[0-9])")
