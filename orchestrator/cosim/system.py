"""The system a run couples: which FMU plays each role, its parameters, the wiring.

Roles are fixed names (``track``, ``wheelrail``, ``vehicle``); each maps to one
FMU file and a dict of start values for its parameters (SI, table base names).
The default system is the three FMUs built into ``build/fmus/`` wired by
:data:`~railcosim.orchestrator.cosim.connections.DEFAULT_CONNECTIONS`; a scenario can
replace any FMU path and add parameters (``[fmu.<role>]``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ..errors import ScenarioError
from .connections import DEFAULT_CONNECTIONS, Connection

ROLES: tuple[str, ...] = ("vehicle", "track", "wheelrail")
#: FMU file stem of each role in the default build.
DEFAULT_FMU_FILES: Mapping[str, str] = MappingProxyType(
    {"track": "Track.fmu", "wheelrail": "WheelRail.fmu", "vehicle": "Vehicle.fmu"}
)
DEFAULT_FMU_DIR = Path("build/fmus")


@dataclass(frozen=True)
class Component:
    """One role of the system: an FMU file and the parameters to set on it."""

    role: str
    path: Path
    parameters: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SystemDescription:
    """Roles -> components, plus every connection (output row -> input row).

    ``mode_row`` names the Integer output row of the ``wheelrail`` role holding
    the contact mode of each wheelset (0 single-point, 1 two-point at the left
    wheel, 2 two-point at the right wheel); the master rejects a step across
    any change of it.
    """

    components: Mapping[str, Component]
    connections: tuple[Connection, ...] = DEFAULT_CONNECTIONS
    mode_role: str = "wheelrail"
    mode_row: str = "mode"

    def __post_init__(self) -> None:
        problems = []
        for c in self.connections:
            for role in (c.source, c.target):
                if role not in self.components:
                    problems.append(f"connection {c.source}.{c.output} -> {c.target}.{c.input}: "
                                    f"role {role!r} has no component; roles: "
                                    f"{', '.join(self.components)}")
        if self.mode_role not in self.components:
            problems.append(f"mode role {self.mode_role!r} has no component")
        if problems:
            raise ScenarioError("system description: " + "; ".join(problems))

    @property
    def roles(self) -> tuple[str, ...]:
        return tuple(self.components)

    def with_parameters(self, role: str, **params: Any) -> SystemDescription:
        """A copy with ``params`` added to (overriding) the role's parameters."""
        comp = self.components[role]
        new = dict(self.components)
        new[role] = replace(comp, parameters={**comp.parameters, **params})
        return replace(self, components=new)

    def with_path(self, role: str, path: Path) -> SystemDescription:
        new = dict(self.components)
        new[role] = replace(self.components[role], path=Path(path))
        return replace(self, components=new)


def default_system(fmu_dir: Path | None = None,
                   parameters: Mapping[str, Mapping[str, Any]] | None = None,
                   paths: Mapping[str, Path] | None = None) -> SystemDescription:
    """The three FMUs in ``fmu_dir`` (default ``build/fmus``) with the default wiring."""
    base = Path(fmu_dir) if fmu_dir is not None else DEFAULT_FMU_DIR
    parameters = parameters or {}
    paths = paths or {}
    comps = {
        role: Component(role, Path(paths.get(role, base / DEFAULT_FMU_FILES[role])),
                        dict(parameters.get(role, {})))
        for role in ROLES
    }
    return SystemDescription(comps)
