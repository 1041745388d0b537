"""A scenario's whole system as one FMI 2.0 co-simulation FMU (fmpy's container FMU).

:func:`export_container` packs the scenario's three FMUs (the default builds or
the scenario's ``[fmu.<role>]`` ones) and their connections
(:data:`~railcosim.orchestrator.cosim.connections.DEFAULT_CONNECTIONS`, element by
element; an optional connection only where both FMUs have the rows) into one
FMU with ``fmpy.container_fmu`` (a compiled host shipped with fmpy that steps the
nested FMUs at a fixed internal step). The container exposes

- every parameter of every nested FMU, as ``<role>.<name>`` (``track.spiral_length``,
  ``vehicle.speed`` ...; vector parameters element by element), its start value the
  scenario's value where the scenario sets it, else the FMU's own start value;
- every output of every nested FMU, as ``<role>.<name>`` (``wheelrail.Y_L[1]``,
  ``wheelrail.mode[1]``, ``vehicle.y_ws[1]`` ...);

and a ``DefaultExperiment`` with the scenario's end time and the fixed step, so
``fmpy simulate system.fmu`` runs the scenario. The container's algorithm (read
from fmpy's source, docs/interfaces.md "The whole system as one FMU"): at
``fmi2ExitInitializationMode`` it copies every connection once, in the order
given, then exits every nested FMU; each ``fmi2DoStep`` of ``n`` fixed steps runs,
``n`` times, ``fmi2DoStep`` of every nested FMU (inputs as they are), then copies
every connection in order (read the source's outputs, set the target's inputs).
The connections are therefore ordered along the dependency chain
Vehicle -> Track -> WheelRail -> (Vehicle, Track), so that each copy reads
outputs whose feedthrough inputs are already those of the new time point.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import uuid
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fmpy import read_model_description
from fmpy.container_fmu.cli import create_container_fmu
from fmpy.container_fmu.config import Component, Configuration
from fmpy.container_fmu.config import Connection as ContainerConnection
from fmpy.model_description import (
    BaseUnit,
    CoSimulation,
    DefaultExperiment,
    ModelDescription,
    ModelVariable,
    Unit,
    Unknown,
)

from ..cosim.connections import Connection
from ..cosim.interface_check import fmu_file_problems
from ..cosim.system import ROLES, SystemDescription
from ..errors import ScenarioError
from ..study.runner import build_system
from ..study.scenario_spec import Scenario
from .ssp import value_text

#: The container's fixed internal step and the DefaultExperiment's step [s].
STEP_S = 0.5e-3
#: Order in which the connections are copied: by source role (see the module docstring).
TRANSFER_ORDER = ("vehicle", "track", "wheelrail")


class ContainerExportError(ScenarioError):
    """The system cannot be packed into one FMU (named FMU missing, bad wiring)."""


def _variables(md: Any) -> dict[str, Any]:
    return {v.name: v for v in md.modelVariables}


def _scalars(variables: Mapping[str, Any], row: str) -> list[Any]:
    """The scalar variables of a row, in element order (``row`` itself if scalar)."""
    if row in variables:
        return [variables[row]]
    out, i = [], 1
    while f"{row}[{i}]" in variables:
        out.append(variables[f"{row}[{i}]"])
        i += 1
    return out


def ordered_connections(system: SystemDescription,
                        variables: Mapping[str, Mapping[str, Any]]) -> list[Connection]:
    """The system's connections that both FMUs can make (optional ones only where
    both rows exist), ordered by source role as :data:`TRANSFER_ORDER`."""
    conns = []
    problems = []
    for c in system.connections:
        outs = _scalars(variables[c.source], c.output)
        ins = _scalars(variables[c.target], c.input)
        if not outs or not ins:
            if not c.optional:
                problems.append(f"{c.source}.{c.output} -> {c.target}.{c.input}: "
                                f"{'output' if not outs else 'input'} row missing")
            continue
        conns.append(c)
    if problems:
        raise ContainerExportError("export-fmu: connections the FMUs cannot make: "
                                   + "; ".join(problems))
    rank = {r: i for i, r in enumerate(TRANSFER_ORDER)}
    return sorted(conns, key=lambda c: rank.get(c.source, len(rank)))


def container_configuration(scenario: Scenario, system: SystemDescription,
                            step_s: float = STEP_S) -> Any:
    """fmpy's :class:`~fmpy.container_fmu.config.Configuration` of the container."""

    roles = [r for r in ROLES if r in system.components]
    comps: dict[str, Any] = {}
    variables: dict[str, dict[str, Any]] = {}
    units: dict[str, Any] = {}
    for role in roles:
        path = Path(system.components[role].path)
        md = read_model_description(str(path))
        comps[role] = Component(name=role, filename=path, modelDescription=md)
        variables[role] = _variables(md)
        for u in md.unitDefinitions:
            units.setdefault(u.name, u)

    time = ModelVariable(type="Real", variability="continuous", causality="independent",
                         name="time", description="simulation time")
    time.unit = "s"  # a unit on every Real variable, the container's own included
    if "s" not in units:
        units["s"] = Unit(name="s", baseUnit=BaseUnit(s=1))
    model_vars = [time]
    mappings: dict[Any, list[tuple[Any, Any]]] = {}
    outputs = []

    def expose(role: str, nested: Any, start: str | None) -> None:
        is_output = nested.causality == "output"
        var = ModelVariable(type=nested.type, name=f"{role}.{nested.name}",
                            causality="output" if is_output else "parameter",
                            variability=nested.variability,
                            initial="calculated" if is_output else "exact",
                            description=nested.description, start=start)
        if nested.type == "Real":
            var.unit = getattr(nested, "unit", None)
        model_vars.append(var)
        mappings[var] = [(comps[role], nested)]
        if is_output:
            outputs.append(var)

    problems = []
    for role in roles:
        scenario_values: dict[str, Any] = {}
        for name, value in system.components[role].parameters.items():
            scalars = _scalars(variables[role], name)
            if not scalars or any(v.causality != "parameter" for v in scalars):
                problems.append(f"{role}: {name!r} is not a parameter of "
                                f"{Path(system.components[role].path).name}")
                continue
            values = (list(value) if isinstance(value, (list, tuple))
                      else [value] * len(scalars))
            if len(values) != len(scalars):
                problems.append(f"{role}.{name}: {len(values)} values for "
                                f"{len(scalars)} elements")
                continue
            scenario_values.update({v.name: value_text(x, v.type)
                                    for v, x in zip(scalars, values, strict=True)})
        for nested in variables[role].values():  # every parameter, in the FMU's order
            if nested.causality == "parameter":
                expose(role, nested, scenario_values.get(nested.name, nested.start))
    if problems:
        raise ContainerExportError("export-fmu: " + "; ".join(problems))
    for role in roles:
        for nested in variables[role].values():
            if nested.causality == "output":
                expose(role, nested, None)

    connections = []
    for c in ordered_connections(system, variables):
        outs = _scalars(variables[c.source], c.output)
        ins = _scalars(variables[c.target], c.input)
        n = min(len(outs), len(ins))
        connections.append(ContainerConnection(comps[c.source], outs[:n],
                                               comps[c.target], ins[:n]))

    md = ModelDescription(
        fmiVersion="2.0", modelName=scenario.name,
        instantiationToken="{" + str(uuid.uuid4()) + "}",
        description=(f"railcosim system '{scenario.name}' as one FMU: "
                     f"{', '.join(roles)} coupled at a fixed step of {step_s:g} s"),
        generationTool="railcosim export-fmu (fmpy container FMU)",
        unitDefinitions=list(units.values()),
        defaultExperiment=DefaultExperiment(startTime="0.0",
                                            stopTime=repr(float(scenario.t_end_s)),
                                            stepSize=repr(float(step_s))),
        coSimulation=CoSimulation(modelIdentifier="container_fmu",
                                  fixedInternalStepSize=float(step_s)),
        modelVariables=model_vars,
        outputs=[Unknown(variable=v) for v in outputs],
        initialUnknowns=[Unknown(variable=v) for v in outputs],
    )
    return Configuration(parallelDoStep=False, modelDescription=md,
                         components=[comps[r] for r in roles], connections=connections,
                         variableMappings=mappings)


def export_container(scenario: Scenario, out: Path, *, fmu_dir: Path | None = None,
                     step_s: float = STEP_S) -> Path:
    """Write the scenario's system as one co-simulation FMU to ``out`` (module docstring)."""
    system = build_system(scenario, fmu_dir)
    missing = fmu_file_problems({role: c.path for role, c in system.components.items()})
    if missing:
        raise ContainerExportError("export-fmu: " + "; ".join(missing))
    config = container_configuration(scenario, system, step_s)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    # beside ``out``: fmpy renames the archive it zips into place
    work = Path(tempfile.mkdtemp(prefix=".railcosim_container_", dir=out.parent))
    try:
        part = out.with_name(out.name + ".part")
        part.unlink(missing_ok=True)
        (work / "unzipped").mkdir()
        create_container_fmu(config, work / "unzipped", part)
        _repack(part, out)
        part.unlink()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return out


#: FMI 2.0 type names -> the container host's (its configuration reader knows only these)
_HOST_TYPES = {"Real": "Float64", "Integer": "Int32"}


def nested_platforms(names: Sequence[str]) -> set[str]:
    """The platforms (``binaries/<platform>/`` folders) every nested FMU of a container
    archive with entries ``names`` has (nested FMUs unpacked in ``resources/<name>/``)."""
    nested: dict[str, set[str]] = {}
    for name in names:
        parts = name.split("/")
        if len(parts) > 4 and parts[0] == "resources" and parts[2] == "binaries" and parts[4]:
            nested.setdefault(parts[1], set()).add(parts[3])
    return set.intersection(*nested.values()) if nested else set()


def _repack(src: Path, dst: Path) -> None:
    """Copy fmpy's archive with three defects of fmpy 0.3.32's ``create_container_fmu``
    mended: the connections' ``variableType`` written as the FMI 2.0 name (``Real``),
    which the host refuses at instantiation ("unknown variant `Real`"); the stray
    ``Container.zip`` the archive picks up of itself; and the container's binaries for
    every platform fmpy ships (darwin64, linux64, win64) whether or not the nested FMUs
    have one, so that the archive declared a platform it cannot run on: only the
    platforms every nested FMU has are kept (:func:`nested_platforms`). Entries
    sorted, fixed timestamps."""
    with zipfile.ZipFile(src) as zin:
        names = sorted(n for n in zin.namelist() if n != "Container.zip")
        keep = nested_platforms(names)
        names = [n for n in names if not (n.startswith("binaries/") and n.count("/") >= 2
                                          and n.split("/")[1] not in keep)]
        tmp = dst.with_name(dst.name + ".tmp")
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
            for name in names:
                data = zin.read(name)
                if name == "resources/container.json":
                    conf = json.loads(data)
                    for c in conf["connections"]:
                        c["variableType"] = _HOST_TYPES.get(c["variableType"],
                                                            c["variableType"])
                    data = json.dumps(conf, indent=1).encode()
                info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = zin.getinfo(name).external_attr
                zout.writestr(info, data)
    tmp.replace(dst)


def exposed_names(path: Path, causality: str) -> Sequence[str]:
    """Names of the container's variables of one causality (for reports and tests)."""
    return [v.name for v in read_model_description(str(path)).modelVariables
            if v.causality == causality]
