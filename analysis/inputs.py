"""What the in-process analyses read: the FMUs' parameter values, per role (model.md §4.3).

The reference solver and the stability analysis read a system exactly as the
three FMUs' ``configure`` reads it: one mapping of parameter values per role,
named as in the role's parameter table (``fmus/track/parameters.py``,
``fmus/vehicle/parameters.py``, ``fmus/wheelrail/parameters.py``); a value left
out takes the table's default. The Wheel-Rail values name their contact table by
``table_file`` (a CSV written by ``fmus/wheelrail/preprocessing``); an empty or
missing ``table_file`` selects the built-in table of ``profile_pair``, computed
once into a cache (:func:`railcosim.analysis.reference_solver.cached_table`).

The orchestrator converts its system description into this
(``railcosim.orchestrator.engines.reference_system.model_inputs``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class ModelInputs:
    """The parameter values of the Track, Vehicle and WheelRail roles (SI, table names)."""

    track: Mapping[str, Any] = field(default_factory=dict)
    vehicle: Mapping[str, Any] = field(default_factory=dict)
    wheelrail: Mapping[str, Any] = field(default_factory=dict)
