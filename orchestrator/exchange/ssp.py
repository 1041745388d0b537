"""SSP 1.0 packages of a scenario's system: export, read back, validate.

An ``.ssp`` written by :func:`export_ssp` is a zip holding

``SystemStructure.ssd``
    one ``System`` with a ``Component`` per role (``vehicle``, ``track``,
    ``wheelrail``; ``source="resources/<File>.fmu"``), each with a ``Connector`` for
    every scalar input, output and parameter of its FMU (type and unit from the
    modelDescription) and a ``ParameterBinding`` to its SSV; a ``Connection`` per
    scalar of every connection row (vector rows element by element,
    ``y_ws[1] -> y_ws[1]`` ...); the ``Units`` used; ``DefaultExperiment`` with the
    scenario's end time;
``resources/<role>.ssv``
    the parameter values the scenario maps onto that FMU (SI, with units), every
    one a ``ParameterSet`` named after the scenario (:func:`parameter_set_name`):
    hosts that apply parameter sets by name (ecos) apply all three with one name;
``resources/<File>.fmu``
    the FMUs themselves;
``resources/railcosim_scenario.toml``, ``resources/railcosim_overrides.json``
    the scenario file and the ``--set`` overrides it was exported with (run
    settings: step policy, output decimation, names).

:func:`~.ssp_load.load_ssp` reads it back into a :class:`SystemDescription`
(:mod:`~railcosim.orchestrator.exchange.ssp_load`, every problem in one
:class:`SspError`). :func:`validate_ssp` checks the SSD and every SSV against the
SSP 1.0 schemas shipped with fmpy (``fmpy/ssp/schema``).
"""

from __future__ import annotations

import io
import json
import re
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

import fmpy
from fmpy import read_model_description
from lxml import etree

from ..cosim.interface_check import fmu_file_problems
from ..cosim.system import SystemDescription
from ..errors import ScenarioError

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
SCENARIO_RESOURCE = "resources/railcosim_scenario.toml"
OVERRIDES_RESOURCE = "resources/railcosim_overrides.json"
_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<i>\d+)\]$")
#: an SSD connector's kind for each FMU variable causality that has one
CONNECTOR_KIND = {"input": "input", "output": "output", "parameter": "parameter",
                  "calculatedParameter": "calculatedParameter"}
_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

for _p, _u in NS.items():
    ET.register_namespace(_p, _u)


class SspError(ScenarioError):
    """A bad SSP package (every problem in one message)."""


class FmuScalar:
    """One scalar variable of an FMU."""

    def __init__(self, v: Any) -> None:
        self.name = v.name
        self.type = v.type
        self.causality = v.causality
        self.unit = getattr(v, "unit", None) or (
            getattr(v.declaredType, "unit", None) if getattr(v, "declaredType", None) else None)
        self.vr = v.valueReference
        m = _ELEMENT.match(v.name)
        self.row, self.index = (m["base"], int(m["i"]) - 1) if m else (v.name, 0)
        self.vector = m is not None


def fmu_scalars(path: Path) -> tuple[dict[str, FmuScalar], Any]:
    """The scalar variables of the FMU at ``path`` by name, and its modelDescription."""
    md = read_model_description(str(path), validate=False)
    return {v.name: FmuScalar(v) for v in md.modelVariables}, md


def _scalar_names(variables: Mapping[str, FmuScalar], row: str) -> list[str]:
    items = sorted((v.index, v.name) for v in variables.values() if v.row == row)
    return [n for _i, n in items]


def _q(ns: str, tag: str) -> str:
    return f"{{{NS[ns]}}}{tag}"


def value_text(value: Any, typ: str) -> str:
    """A value as SSP/FMI XML writes it for an FMI type (``true``, ``repr`` of a float)."""
    if typ == "Boolean":
        return "true" if bool(value) else "false"
    if typ == "Real":
        return repr(float(value))
    if typ == "Integer":
        return str(int(value))
    return str(value)


def parameter_set_name(scenario: Any) -> str:
    """The name of the exported parameter set: the scenario's name, the same in every
    component's SSV (ecos gathers the components' sets of one name into one set and
    applies it only when given that name, ``init(parameter_set=...)``)."""
    return str(scenario.name)


def _ssv(set_name: str, params: Mapping[str, Any], variables: Mapping[str, FmuScalar],
         units: dict[str, Any]) -> bytes:
    root = ET.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": set_name})
    ps = ET.SubElement(root, _q("ssv", "Parameters"))
    for name, value in params.items():
        names = _scalar_names(variables, name) or [name]
        values = list(value) if isinstance(value, (list, tuple)) else [value] * len(names)
        for scalar, v in zip(names, values, strict=True):
            var = variables.get(scalar)
            typ = var.type if var is not None else "Real"
            p = ET.SubElement(ps, _q("ssv", "Parameter"), {"name": scalar})
            attrs = {"value": value_text(v, typ)}
            if typ == "Real" and var is not None and var.unit:
                attrs["unit"] = var.unit
            ET.SubElement(p, _q("ssv", typ), attrs)
    used = sorted({v.unit for n in params for s in (_scalar_names(variables, n) or [n])
                   if (v := variables.get(s)) is not None and v.type == "Real" and v.unit})
    if used:
        _units(root, "ssv", used, units)
    return _xml(root)


def _units(parent: ET.Element, ns: str, names: list[str], units: Mapping[str, Any]) -> None:
    us = ET.SubElement(parent, _q(ns, "Units"))
    for name in names:
        u = ET.SubElement(us, _q("ssc", "Unit"), {"name": name})
        bu = units.get(name)
        attrs = {}
        if bu is not None:
            for k in _BASE_UNITS:
                e = int(getattr(bu, k, 0) or 0)
                if e:
                    attrs[k] = str(e)
            for k, default in (("factor", 1.0), ("offset", 0.0)):
                val = float(getattr(bu, k, default) or default)
                if val != default:
                    attrs[k] = repr(val)
        ET.SubElement(u, _q("ssc", "BaseUnit"), attrs)


def _xml(root: ET.Element) -> bytes:
    ET.indent(root)
    buf = io.BytesIO()
    ET.ElementTree(root).write(buf, encoding="UTF-8", xml_declaration=True)
    return buf.getvalue()


def export_ssp(scenario: Any, system: SystemDescription, out: Path, *,
               overrides: Mapping[str, str] | None = None) -> Path:
    """Write the SSP of ``scenario``'s ``system`` (:func:`~.runner.build_system`; see the
    module docstring) to ``out``; ``overrides``: the ``--set`` values ``scenario`` was
    loaded with (kept for the run)."""
    problems = fmu_file_problems({role: c.path for role, c in system.components.items()})
    if problems:
        raise SspError("export-ssp: " + "; ".join(problems))
    variables: dict[str, dict[str, FmuScalar]] = {}
    units: dict[str, Any] = {}
    for role, comp in system.components.items():
        variables[role], md = fmu_scalars(Path(comp.path))
        for ud in md.unitDefinitions:
            units.setdefault(ud.name, ud.baseUnit)
    conns = [c for c in system.connections if not c.optional
             or (_scalar_names(variables[c.source], c.output)
                 and _scalar_names(variables[c.target], c.input))]
    root = ET.Element(_q("ssd", "SystemStructureDescription"),
                      {"version": "1.0", "name": scenario.name})
    sysel = ET.SubElement(root, _q("ssd", "System"), {"name": scenario.name,
                                                      "description": scenario.description})
    elements = ET.SubElement(sysel, _q("ssd", "Elements"))
    used_units: set[str] = set()
    files: dict[str, bytes] = {}
    for role, comp in system.components.items():
        src = f"resources/{Path(comp.path).name}"
        el = ET.SubElement(elements, _q("ssd", "Component"),
                           {"name": role, "type": "application/x-fmu-sharedlibrary",
                            "source": src})
        cs = ET.SubElement(el, _q("ssd", "Connectors"))
        for v in sorted(variables[role].values(), key=lambda v: v.vr):
            if v.causality not in CONNECTOR_KIND:
                continue
            c = ET.SubElement(cs, _q("ssd", "Connector"), {"name": v.name,
                                                           "kind": CONNECTOR_KIND[v.causality]})
            attrs = {"unit": v.unit} if v.type == "Real" and v.unit else {}
            ET.SubElement(c, _q("ssc", v.type), attrs)
            if attrs:
                used_units.add(v.unit)
        pb = ET.SubElement(el, _q("ssd", "ParameterBindings"))
        ET.SubElement(pb, _q("ssd", "ParameterBinding"),
                      {"source": f"resources/{role}.ssv"})
        files[f"resources/{role}.ssv"] = _ssv(parameter_set_name(scenario), comp.parameters,
                                              variables[role], units)
        files[src] = Path(comp.path).read_bytes()
    cel = ET.SubElement(sysel, _q("ssd", "Connections"))
    for c in conns:
        outs = _scalar_names(variables[c.source], c.output)
        ins = _scalar_names(variables[c.target], c.input)
        for o, i in zip(outs, ins, strict=False):
            ET.SubElement(cel, _q("ssd", "Connection"),
                          {"startElement": c.source, "startConnector": o,
                           "endElement": c.target, "endConnector": i})
    _units(root, "ssd", sorted(used_units), units)
    ET.SubElement(root, _q("ssd", "DefaultExperiment"),
                  {"startTime": "0.0", "stopTime": repr(float(scenario.t_end_s))})
    files["SystemStructure.ssd"] = _xml(root)
    if scenario.source is not None and Path(scenario.source).is_file():
        files[SCENARIO_RESOURCE] = Path(scenario.source).read_bytes()
        files[OVERRIDES_RESOURCE] = json.dumps(dict(overrides or {}), indent=1).encode()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        rest = sorted(n for n in files if n != "SystemStructure.ssd")
        for name in ["SystemStructure.ssd", *rest]:
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            zf.writestr(info, files[name])
    tmp.replace(out)
    return out


def validate_ssp(path: Path) -> list[str]:
    """Schema problems of the SSD and every SSV in ``path`` (empty: valid SSP 1.0)."""
    schema_dir = Path(fmpy.__file__).parent / "ssp" / "schema"
    problems = []
    with zipfile.ZipFile(path) as zf:
        checks = [("SystemStructure.ssd", "SystemStructureDescription.xsd")]
        checks += [(n, "SystemStructureParameterValues.xsd") for n in zf.namelist()
                   if n.endswith(".ssv")]
        for name, xsd in checks:
            schema = etree.XMLSchema(file=str(schema_dir / xsd))
            try:
                doc = etree.fromstring(zf.read(name))
            except (KeyError, etree.XMLSyntaxError) as exc:
                problems.append(f"{name}: {exc}")
                continue
            if not schema.validate(doc):
                problems.extend(f"{name} (line {e.line}): {e.message}" for e in schema.error_log)
    return problems
