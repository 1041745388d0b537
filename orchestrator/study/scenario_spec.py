"""The validated scenario: :class:`Scenario` and its :class:`TrackSpec`, SI throughout.

What :func:`~railcosim.orchestrator.study.scenario.load_scenario` returns (the file
format is in :mod:`.scenario`'s docstring); :mod:`.parameter_binding` maps its
values onto the FMU parameters.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..report.wear import CoefficientSet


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
