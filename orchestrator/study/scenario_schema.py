"""The scenario file's schema: every section's keys with their kind, unit, default and
allowed values (:data:`SCHEMA`), the keys each step policy reads, the required keys.

The ``[track]``, ``[vehicle]`` and ``[contact]`` keys are bound to FMU parameters
(:mod:`.parameter_binding`) and take their unit, default and allowed values from
those parameters' table rows; ``[run] engine`` takes its names from the engine
registry (:mod:`~railcosim.orchestrator.engines.registry`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from railcosim.fmus.common.parameters import Bounds

from ..engines.registry import DEFAULT_ENGINE, ENGINES
from ..report.wear import DEFAULT_SET
from . import parameter_binding as binding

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

FMU_KEYS = ("path", "parameters")

#: Which step keys each policy reads (others are reported as not used).
POLICY_KEYS = {
    "paper": ("tread_step", "flange_step"),
    "coarse_tread": ("flange_step",),  # its tread step is the measured one (step_policies)
    "fixed": ("step",),
    "step_doubling": ("initial_step", "min_step", "max_step", "rtol", "atol"),
}
COMMON_STEP_KEYS = ("policy", "switch_tolerance", "max_rejections")
#: The keys a scenario must give (their schema has no default).
REQUIRED = {"vehicle": ("speed", "truck"), "contact": ("profile",), "run": ("t_end",)}
