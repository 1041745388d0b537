"""fmus/common/units.py against pint, an independent unit library (docs/model.md §0)."""

from __future__ import annotations

import pint
import pytest

from railcosim.fmus.common import units
from railcosim.fmus.vehicle.parameter_set import unit_of

U = pint.UnitRegistry()

#: a representative SI unit of each dimension name of the table
SI_OF = {"dimensionless": "dimensionless", "length": "m", "force": "N", "mass": "kg",
         "inertia": "kg*m**2", "stiffness": "N/m", "damping": "N*s/m",
         "rot_stiffness": "N*m/rad", "rot_damping": "N*m*s/rad", "torque": "N*m"}


def _pint(spelling: str) -> pint.Quantity:
    return U.Quantity(1.0, "dimensionless" if spelling == "-" else spelling.replace("^", "**"))


@pytest.mark.parametrize("name, spelling, si", [
    ("FT", "ft", "m"), ("IN", "in", "m"), ("LB", "lb", "kg"), ("LBF", "lbf", "N"),
    ("SLUG", "slug", "kg"), ("G0", "standard_gravity", "m/s**2"), ("MPH", "mph", "m/s"),
])
def test_each_constant_is_pints(name, spelling, si):
    assert getattr(units, name) == pytest.approx(U.Quantity(1.0, spelling).to(si).magnitude,
                                                 rel=1e-15)


def test_the_pound_force_is_the_pound_mass_under_standard_gravity():
    assert units.LBF == pytest.approx(units.LB * units.G0, rel=1e-15)
    assert units.SLUG == pytest.approx(units.LBF / units.FT, rel=1e-15)


@pytest.mark.parametrize("spelling", list(units.UNITS))
def test_each_spelling_reads_as_pint_reads_it(spelling):
    unit = units.UNITS[spelling]
    q = _pint(spelling)
    # same dimension (pint raises on a conversion between dimensions) and the same factor
    assert q.to(SI_OF[unit.dimension]).magnitude == pytest.approx(unit.factor, rel=1e-14)


@pytest.mark.parametrize("alias, spelling", list(units.TABLE1_POUND_FORCE.items()))
def test_table1_pound_force_spellings(alias, spelling):
    # pint reads Table 1's 'lb' as the pound mass, so 'lb/ft' is no stiffness ...
    assert _pint(alias).dimensionality != _pint(spelling).dimensionality
    # ... and the vehicle sets read it as the lbf spelling it stands for
    unit = units.UNITS[spelling]
    assert unit_of(alias, unit.dimension) == unit
    assert unit_of(spelling, unit.dimension) == unit


def test_pound_mass_is_not_a_force():
    assert unit_of("lb", "mass") == units.UNITS["lb"]
    assert unit_of("lb", "force") == units.UNITS["lbf"]
    assert unit_of("kg", "force") is None


def test_a_vehicle_override_in_lbf_equals_table1s_spelling():
    from railcosim.fmus.vehicle.parameter_set import load_design

    a = load_design("conventional", "new_aar", {"k_px": (1.2e5, "lbf/ft")})
    b = load_design("conventional", "new_aar", {"k_px": (1.2e5, "lb/ft")})
    assert a.k_px == b.k_px == pytest.approx(1.2e5 * 4.4482216152605 / 0.3048, rel=1e-15)
