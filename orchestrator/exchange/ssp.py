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

:func:`load_ssp` reads it back into a :class:`SystemDescription` (components,
parameters and connections from the SSD and SSVs only; the scenario file gives
the run settings). It collects every problem (missing FMU, dangling connection,
unit mismatch, parameter for a variable the FMU does not have, a connector whose
kind does not match the FMU variable's causality) and raises one
:class:`SspError`. :func:`validate_ssp` checks the SSD and every SSV against the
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

from ..cosim.connections import Connection
from ..cosim.interface_check import fmu_file_problems
from ..cosim.system import ROLES, Component, SystemDescription
from ..errors import ScenarioError

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
SCENARIO_RESOURCE = "resources/railcosim_scenario.toml"
OVERRIDES_RESOURCE = "resources/railcosim_overrides.json"
_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<i>\d+)\]$")
_KIND = {"input": "input", "output": "output", "parameter": "parameter",
         "calculatedParameter": "calculatedParameter"}
_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

for _p, _u in NS.items():
    ET.register_namespace(_p, _u)


class SspError(ScenarioError):
    """A bad SSP package (every problem in one message)."""


class _Var:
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


def _variables(path: Path) -> tuple[dict[str, _Var], Any]:
    from fmpy import read_model_description

    md = read_model_description(str(path), validate=False)
    return {v.name: _Var(v) for v in md.modelVariables}, md


def _scalar_names(variables: Mapping[str, _Var], row: str) -> list[str]:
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


def _ssv(set_name: str, params: Mapping[str, Any], variables: Mapping[str, _Var],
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
    variables: dict[str, dict[str, _Var]] = {}
    units: dict[str, Any] = {}
    for role, comp in system.components.items():
        variables[role], md = _variables(Path(comp.path))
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
            if v.causality not in _KIND:
                continue
            c = ET.SubElement(cs, _q("ssd", "Connector"), {"name": v.name,
                                                           "kind": _KIND[v.causality]})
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
    import fmpy
    from lxml import etree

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


def _parse_value(text: str, typ: str) -> Any:
    if typ == "Real":
        return float(text)
    if typ == "Integer":
        return int(text)
    if typ == "Boolean":
        return text.strip().lower() in ("true", "1")
    return text


def load_ssp(path: Path, workdir: Path) -> tuple[SystemDescription, bytes | None,
                                                 float | None, dict[str, str]]:
    """The system of an SSP (FMUs extracted into ``workdir``), the embedded scenario
    file (or None), the DefaultExperiment stop time (or None) and the stored overrides."""
    path = Path(path)
    where = path.name
    if not path.is_file():
        raise SspError(f"{path}: " + ("is a folder, not an SSP package" if path.is_dir()
                                      else "no such file"))
    try:
        zf = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as exc:
        raise SspError(f"{path}: not an SSP (zip) package: {exc}") from exc
    with zf:
        names = set(zf.namelist())
        if "SystemStructure.ssd" not in names:
            raise SspError(f"{where}: no SystemStructure.ssd in the package")
        try:
            root = ET.fromstring(zf.read("SystemStructure.ssd"))
        except ET.ParseError as exc:
            raise SspError(f"{where}: SystemStructure.ssd: {exc}") from exc
        problems: list[str] = []
        system = root.find("ssd:System", NS)
        if system is None:
            raise SspError(f"{where}: SystemStructure.ssd has no ssd:System")
        comps: dict[str, Component] = {}
        #: components of the SSD whose FMU is missing or unreadable: reported once, and
        #: their connections are not reported again (one problem per cause)
        unloaded: set[str] = set()
        variables: dict[str, dict[str, _Var]] = {}
        connectors: dict[str, dict[str, tuple[str, str | None]]] = {}
        workdir = Path(workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        for el in system.findall("ssd:Elements/ssd:Component", NS):
            role, src = el.get("name", ""), el.get("source", "")
            if src not in names:
                fmus = sorted(n for n in names if n.endswith(".fmu"))
                problems.append(f"component {role!r}: FMU {src!r} is not in the package "
                                f"(has: {', '.join(fmus) or 'no FMU'})")
                unloaded.add(role)
                continue
            dest = workdir / role / Path(src).name
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_bytes(zf.read(src))
            try:
                variables[role], _md = _variables(dest)
            except Exception as exc:
                problems.append(f"component {role!r}: {src} is not a readable FMU: {exc}")
                unloaded.add(role)
                continue
            fvars = variables[role]
            connectors[role] = {}
            for c in el.findall("ssd:Connectors/ssd:Connector", NS):
                cname, kind = c.get("name", ""), c.get("kind", "")
                typ_el = next(iter(c), None)
                unit = typ_el.get("unit") if typ_el is not None else None
                connectors[role][cname] = (kind, unit)
                v = fvars.get(cname)
                if v is None:
                    problems.append(f"component {role!r}: connector {cname!r} is not a "
                                    f"variable of {Path(src).name}")
                    continue
                if _KIND.get(v.causality) != kind:
                    problems.append(f"component {role!r}: connector {cname!r} has kind "
                                    f"{kind!r}; the FMU variable's causality is {v.causality!r}")
                if unit is not None and v.unit is not None and unit != v.unit:
                    problems.append(f"component {role!r}: connector {cname!r} unit {unit!r}; "
                                    f"the FMU variable's unit is {v.unit!r}")
            params: dict[str, Any] = {}
            for pb in el.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                sets = []
                ssv = pb.get("source")
                if ssv is not None:
                    if ssv not in names:
                        problems.append(f"component {role!r}: parameter set {ssv!r} is not "
                                        "in the package")
                        continue
                    sets.append((ssv, ET.fromstring(zf.read(ssv))))
                sets += [("inline", s) for s in pb.findall("ssd:ParameterValues/ssv:ParameterSet",
                                                          NS)]
                for sname, ps in sets:
                    for p in ps.findall("ssv:Parameters/ssv:Parameter", NS):
                        pname = p.get("name", "")
                        val_el = next(iter(p), None)
                        v = fvars.get(pname)
                        if v is None or v.causality != "parameter":
                            have = sorted({x.row for x in fvars.values()
                                           if x.causality == "parameter"})
                            problems.append(f"component {role!r} ({sname}): parameter "
                                            f"{pname!r} is not a parameter of {Path(src).name}; "
                                            f"parameters: {', '.join(have)}")
                            continue
                        if val_el is None:
                            problems.append(f"component {role!r} ({sname}): parameter "
                                            f"{pname!r} has no value")
                            continue
                        typ = val_el.tag.split("}")[-1]
                        unit = val_el.get("unit")
                        if typ == "Real" and unit is not None and v.unit and unit != v.unit:
                            problems.append(f"component {role!r} ({sname}): parameter "
                                            f"{pname!r} in {unit!r}; the FMU variable's unit "
                                            f"is {v.unit!r}")
                            continue
                        try:
                            value = _parse_value(val_el.get("value", ""), v.type)
                        except ValueError:
                            problems.append(f"component {role!r} ({sname}): parameter "
                                            f"{pname!r} = {val_el.get('value')!r} is not a "
                                            f"{v.type}")
                            continue
                        if v.vector:
                            params.setdefault(v.row, {})[v.index] = value
                        else:
                            params[pname] = value
            for k, val in list(params.items()):
                if isinstance(val, dict):
                    params[k] = [val[i] for i in sorted(val)]
            comps[role] = Component(role, dest, params)
        # connections, scalar by scalar, grouped back into rows
        pairs: dict[tuple[str, str, str, str], list[tuple[int, int]]] = {}
        for c in system.findall("ssd:Connections/ssd:Connection", NS):
            se, sc_, ee, ec = (c.get("startElement", ""), c.get("startConnector", ""),
                               c.get("endElement", ""), c.get("endConnector", ""))
            label = f"connection {se}.{sc_} -> {ee}.{ec}"
            bad = False
            if unloaded & {se, ee}:
                continue  # its component's FMU is already reported
            for el_name, conn in ((se, sc_), (ee, ec)):
                if el_name not in connectors:
                    problems.append(f"{label}: no component {el_name!r} (components: "
                                    f"{', '.join(sorted(connectors))})")
                    bad = True
                elif conn not in connectors[el_name] or conn not in variables[el_name]:
                    problems.append(f"{label}: component {el_name!r} has no connector {conn!r}")
                    bad = True
            if bad:
                continue
            (k1, u1), (k2, u2) = connectors[se][sc_], connectors[ee][ec]
            if k1 != "output" or k2 != "input":
                problems.append(f"{label}: connects a {k1} to a {k2}; allowed: output -> input")
                continue
            u1 = u1 or variables[se][sc_].unit
            u2 = u2 or variables[ee][ec].unit
            if u1 != u2 and c.get("suppressUnitConversion", "false") != "true":
                problems.append(f"{label}: unit mismatch, {u1!r} -> {u2!r}")
                continue
            vs, vt = variables[se][sc_], variables[ee][ec]
            pairs.setdefault((se, vs.row, ee, vt.row), []).append((vs.index, vt.index))
        conns = []
        for (se, srow, ee, trow), idx in pairs.items():
            idx.sort()
            if any(a != b or a != k for k, (a, b) in enumerate(idx)):
                problems.append(f"connection {se}.{srow} -> {ee}.{trow}: rows must be connected "
                                f"element by element from [1] (got {idx})")
                continue
            conns.append(Connection(se, srow, ee, trow))
        missing = [r for r in ROLES if r not in comps and r not in unloaded]
        if missing:
            problems.append(f"components {', '.join(missing)} are missing; an SSP for railcosim "
                            f"has the components {', '.join(ROLES)}")
        extra = [r for r in comps if r not in ROLES]
        if extra:
            problems.append(f"components {', '.join(extra)}: unknown role; "
                            f"allowed: {', '.join(ROLES)}")
        if problems:
            raise SspError(f"{where}: {len(problems)} problem(s):\n  - " + "\n  - ".join(problems))
        scenario_text = zf.read(SCENARIO_RESOURCE) if SCENARIO_RESOURCE in names else None
        stored = json.loads(zf.read(OVERRIDES_RESOURCE)) if OVERRIDES_RESOURCE in names else {}
    de = root.find("ssd:DefaultExperiment", NS)
    stop = float(de.get("stopTime")) if de is not None and de.get("stopTime") else None
    ordered = {r: comps[r] for r in ROLES}
    return (SystemDescription(ordered, connections=tuple(conns)), scenario_text, stop,
            stored)
