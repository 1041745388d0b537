"""Write an FMI 2.0 modelDescription.xml from a variable table (build time only).

pythonfmu's own description has no units, no ``InitialUnknowns`` and no output
dependencies, so ``fmpy validate`` complains; this writer produces the complete
description from the same table the slave registers from, so value references
agree by construction (both enumerate :func:`variables.expand`).
"""

from __future__ import annotations

import hashlib
import uuid
from collections.abc import Sequence
from xml.dom.minidom import parseString
from xml.etree.ElementTree import Element, SubElement, tostring

from ..common.variables import UNIT_BASE, ScalarView, Var, expand
from .registry import FmuSpec

#: CoSimulation capabilities of every railcosim FMU (pythonfmu runtime).
CAPABILITIES = {
    "needsExecutionTool": "true",  # the host's Python interpreter with numpy
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "maxOutputDerivativeOrder": "0",
    "canRunAsynchronuously": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "false",
}

LOG_CATEGORIES = {
    "logStatusWarning": "Log messages with fmi2Warning status.",
    "logStatusDiscard": "Log messages with fmi2Discard status.",
    "logStatusError": "Log messages with fmi2Error status.",
    "logStatusFatal": "Log messages with fmi2Fatal status.",
    "logAll": "Log all messages.",
}

_BASE_ORDER = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _fmt(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _initial(var: Var) -> str | None:
    if var.causality == "output" or var.causality == "local":
        return "calculated"
    return None  # parameters: exact (default); inputs: no initial attribute


def build_xml(spec: FmuSpec, table: Sequence[Var], *, guid: str, generation_date: str,
              version: str) -> bytes:
    """The modelDescription as pretty-printed UTF-8 XML bytes."""
    root = Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": spec.identifier,
        "guid": guid,
        "description": spec.description,
        "author": "railcosim developers",
        "version": version,
        "license": "Apache-2.0",
        "generationTool": f"railcosim {version} (pythonfmu runtime)",
        "generationDateAndTime": generation_date,
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    SubElement(root, "CoSimulation", {"modelIdentifier": spec.identifier, **CAPABILITIES})

    used_units = sorted({v.unit for v in table if v.type == "Real"})
    units = SubElement(root, "UnitDefinitions")
    for name in used_units:
        unit = SubElement(units, "Unit", {"name": name})
        base = UNIT_BASE[name]
        SubElement(unit, "BaseUnit", {k: str(base[k]) for k in _BASE_ORDER if k in base})

    cats = SubElement(root, "LogCategories")
    for name, desc in LOG_CATEGORIES.items():
        SubElement(cats, "Category", {"name": name, "description": desc})

    SubElement(root, "DefaultExperiment", {
        "startTime": "0.0", "stopTime": "1.0", "stepSize": _fmt(float(spec.default_step)),
    })

    scalars: list[ScalarView] = list(expand(table))
    index_of: dict[str, list[int]] = {}
    mv = SubElement(root, "ModelVariables")
    for pos, sv in enumerate(scalars, start=1):
        var = sv.var
        index_of.setdefault(var.name, []).append(pos)
        attrs = {
            "name": sv.fmi_name,
            "valueReference": str(sv.value_reference),
            "causality": var.causality,
            "variability": var.fmi_variability,
        }
        initial = _initial(var)
        if initial is not None:
            attrs["initial"] = initial
        if var.description:
            attrs["description"] = var.description
        node = SubElement(mv, "ScalarVariable", attrs)
        type_attrs: dict[str, str] = {}
        if var.type == "Real":
            type_attrs["unit"] = var.unit
        if initial is None:
            type_attrs["start"] = _fmt(var.start_values()[sv.index or 0])
        SubElement(node, var.type, type_attrs)

    structure = SubElement(root, "ModelStructure")
    outputs = [(pos, sv) for pos, sv in enumerate(scalars, start=1)
               if sv.var.causality == "output"]
    if outputs:
        out_node = SubElement(structure, "Outputs")
        for pos, sv in outputs:
            deps: list[int] = []
            for name in sv.var.depends_on:
                deps.extend(index_of[name])
            attrs = {"index": str(pos), "dependencies": " ".join(map(str, sorted(deps)))}
            if deps:
                attrs["dependenciesKind"] = " ".join(["dependent"] * len(deps))
            SubElement(out_node, "Unknown", attrs)
        init_node = SubElement(structure, "InitialUnknowns")
        for pos, _sv in outputs:
            SubElement(init_node, "Unknown", {"index": str(pos)})

    xml = parseString(tostring(root, "utf-8")).toprettyxml(indent="  ", encoding="UTF-8")
    return xml


def content_guid(spec: FmuSpec, table: Sequence[Var], files: dict[str, bytes],
                 version: str) -> str:
    """A GUID derived from the interface and every bundled file (stable across builds)."""
    digest = hashlib.sha256()
    digest.update(build_xml(spec, table, guid="", generation_date="", version=version))
    for name in sorted(files):
        digest.update(name.encode())
        digest.update(hashlib.sha256(files[name]).digest())
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"
