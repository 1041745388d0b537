"""SSP 1.0 packages read back: the system of an ``.ssp`` and the run it describes.

:func:`load_ssp` reads a package written by :func:`~.ssp.export_ssp` into a
:class:`SystemDescription` (components, parameters and connections from the SSD and SSVs
only; the scenario file gives the run settings). It collects every problem (missing FMU,
dangling connection, unit mismatch, parameter for a variable the FMU does not have, a
connector whose kind does not match the FMU variable's causality) and raises one
:class:`~.ssp.SspError`. :func:`load_ssp_run` adds the run settings for
``railcosim run system.ssp``.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any
from xml.etree import ElementTree as ET

from ..cosim.connections import Connection
from ..cosim.system import ROLES, Component, SystemDescription
from .ssp import (
    CONNECTOR_KIND,
    NS,
    OVERRIDES_RESOURCE,
    SCENARIO_RESOURCE,
    FmuScalar,
    SspError,
    fmu_scalars,
)


def _parse_value(text: str, typ: str) -> Any:
    if typ == "Real":
        return float(text)
    if typ == "Integer":
        return int(text)
    if typ == "Boolean":
        return text.strip().lower() in ("true", "1")
    return text


def _open_package(path: Path) -> zipfile.ZipFile:
    """The SSP archive at ``path`` (a missing file, a folder or a non-zip refused)."""
    if not path.is_file():
        raise SspError(f"{path}: " + ("is a folder, not an SSP package" if path.is_dir()
                                      else "no such file"))
    try:
        return zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as exc:
        raise SspError(f"{path}: not an SSP (zip) package: {exc}") from exc


def _system_structure(zf: zipfile.ZipFile, names: set[str],
                      where: str) -> tuple[ET.Element, ET.Element]:
    """The root of ``SystemStructure.ssd`` and its ``ssd:System``."""
    if "SystemStructure.ssd" not in names:
        raise SspError(f"{where}: no SystemStructure.ssd in the package")
    try:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
    except ET.ParseError as exc:
        raise SspError(f"{where}: SystemStructure.ssd: {exc}") from exc
    system = root.find("ssd:System", NS)
    if system is None:
        raise SspError(f"{where}: SystemStructure.ssd has no ssd:System")
    return root, system


def _extract_fmu(el: ET.Element, zf: zipfile.ZipFile, names: set[str], workdir: Path,
                 problems: list[str]) -> tuple[Path, dict[str, FmuScalar]] | None:
    """A component's FMU written to ``workdir/<role>/`` and its variables, or None (the
    problem appended) when it is not in the package or not a readable FMU."""
    role, src = el.get("name", ""), el.get("source", "")
    if src not in names:
        fmus = sorted(n for n in names if n.endswith(".fmu"))
        problems.append(f"component {role!r}: FMU {src!r} is not in the package "
                        f"(has: {', '.join(fmus) or 'no FMU'})")
        return None
    dest = workdir / role / Path(src).name
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_bytes(zf.read(src))
    try:
        fvars, _md = fmu_scalars(dest)
    except Exception as exc:
        problems.append(f"component {role!r}: {src} is not a readable FMU: {exc}")
        return None
    return dest, fvars


def _connectors(el: ET.Element, fvars: Mapping[str, FmuScalar],
                problems: list[str]) -> dict[str, tuple[str, str | None]]:
    """A component's connectors (name -> kind, unit), each checked against its FMU
    variable (exists, kind matches the causality, same unit)."""
    role, src = el.get("name", ""), el.get("source", "")
    out: dict[str, tuple[str, str | None]] = {}
    for c in el.findall("ssd:Connectors/ssd:Connector", NS):
        cname, kind = c.get("name", ""), c.get("kind", "")
        typ_el = next(iter(c), None)
        unit = typ_el.get("unit") if typ_el is not None else None
        out[cname] = (kind, unit)
        v = fvars.get(cname)
        if v is None:
            problems.append(f"component {role!r}: connector {cname!r} is not a "
                            f"variable of {Path(src).name}")
            continue
        if CONNECTOR_KIND.get(v.causality) != kind:
            problems.append(f"component {role!r}: connector {cname!r} has kind "
                            f"{kind!r}; the FMU variable's causality is {v.causality!r}")
        if unit is not None and v.unit is not None and unit != v.unit:
            problems.append(f"component {role!r}: connector {cname!r} unit {unit!r}; "
                            f"the FMU variable's unit is {v.unit!r}")
    return out


def _parameter_sets(el: ET.Element, zf: zipfile.ZipFile, names: set[str],
                    problems: list[str]) -> Iterator[tuple[str, ET.Element]]:
    """A component's parameter sets (name, ``ssv:ParameterSet``): each binding's SSV
    file, then its inline sets (lazily, so that problems keep the package's order)."""
    role = el.get("name", "")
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
        yield from sets


def _parameter_value(role: str, src: str, sname: str, p: ET.Element,
                     fvars: Mapping[str, FmuScalar],
                     problems: list[str]) -> tuple[FmuScalar, Any] | None:
    """One ``ssv:Parameter`` as (its FMU variable, its value), or None (the problem
    appended): not a parameter of the FMU, no value, another unit, not of the type."""
    pname = p.get("name", "")
    val_el = next(iter(p), None)
    v = fvars.get(pname)
    if v is None or v.causality != "parameter":
        have = sorted({x.row for x in fvars.values() if x.causality == "parameter"})
        problems.append(f"component {role!r} ({sname}): parameter "
                        f"{pname!r} is not a parameter of {Path(src).name}; "
                        f"parameters: {', '.join(have)}")
        return None
    if val_el is None:
        problems.append(f"component {role!r} ({sname}): parameter "
                        f"{pname!r} has no value")
        return None
    typ = val_el.tag.split("}")[-1]
    unit = val_el.get("unit")
    if typ == "Real" and unit is not None and v.unit and unit != v.unit:
        problems.append(f"component {role!r} ({sname}): parameter "
                        f"{pname!r} in {unit!r}; the FMU variable's unit "
                        f"is {v.unit!r}")
        return None
    try:
        value = _parse_value(val_el.get("value", ""), v.type)
    except ValueError:
        problems.append(f"component {role!r} ({sname}): parameter "
                        f"{pname!r} = {val_el.get('value')!r} is not a "
                        f"{v.type}")
        return None
    return v, value


def _parameters(el: ET.Element, zf: zipfile.ZipFile, names: set[str],
                fvars: Mapping[str, FmuScalar], problems: list[str]) -> dict[str, Any]:
    """A component's parameter values from its parameter sets (vector elements
    ``name[i]`` gathered into lists)."""
    role, src = el.get("name", ""), el.get("source", "")
    params: dict[str, Any] = {}
    for sname, ps in _parameter_sets(el, zf, names, problems):
        for p in ps.findall("ssv:Parameters/ssv:Parameter", NS):
            found = _parameter_value(role, src, sname, p, fvars, problems)
            if found is None:
                continue
            v, value = found
            if v.vector:
                params.setdefault(v.row, {})[v.index] = value
            else:
                params[p.get("name", "")] = value
    for k, val in list(params.items()):
        if isinstance(val, dict):
            params[k] = [val[i] for i in sorted(val)]
    return params


def _connections(system: ET.Element, variables: Mapping[str, Mapping[str, FmuScalar]],
                 connectors: Mapping[str, Mapping[str, tuple[str, str | None]]],
                 unloaded: set[str], problems: list[str]) -> list[Connection]:
    """The SSD's connections, scalar by scalar, grouped back into rows (output -> input,
    same unit, vector rows element by element from ``[1]``)."""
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
    return conns


def _role_problems(comps: Mapping[str, Component], unloaded: set[str]) -> list[str]:
    """Roles the package lacks (beyond those whose FMU is already reported) or does not
    know."""
    problems = []
    missing = [r for r in ROLES if r not in comps and r not in unloaded]
    if missing:
        problems.append(f"components {', '.join(missing)} are missing; an SSP for railcosim "
                        f"has the components {', '.join(ROLES)}")
    extra = [r for r in comps if r not in ROLES]
    if extra:
        problems.append(f"components {', '.join(extra)}: unknown role; "
                        f"allowed: {', '.join(ROLES)}")
    return problems


def load_ssp(path: Path, workdir: Path) -> tuple[SystemDescription, bytes | None,
                                                 float | None, dict[str, str]]:
    """The system of an SSP (FMUs extracted into ``workdir``), the embedded scenario
    file (or None), the DefaultExperiment stop time (or None) and the stored overrides."""
    path = Path(path)
    where = path.name
    with _open_package(path) as zf:
        names = set(zf.namelist())
        root, system = _system_structure(zf, names, where)
        problems: list[str] = []
        comps: dict[str, Component] = {}
        #: components of the SSD whose FMU is missing or unreadable: reported once, and
        #: their connections are not reported again (one problem per cause)
        unloaded: set[str] = set()
        variables: dict[str, dict[str, FmuScalar]] = {}
        connectors: dict[str, dict[str, tuple[str, str | None]]] = {}
        workdir = Path(workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        for el in system.findall("ssd:Elements/ssd:Component", NS):
            role = el.get("name", "")
            fmu = _extract_fmu(el, zf, names, workdir, problems)
            if fmu is None:
                unloaded.add(role)
                continue
            dest, variables[role] = fmu
            connectors[role] = _connectors(el, variables[role], problems)
            comps[role] = Component(role, dest,
                                    _parameters(el, zf, names, variables[role], problems))
        conns = _connections(system, variables, connectors, unloaded, problems)
        problems += _role_problems(comps, unloaded)
        if problems:
            raise SspError(f"{where}: {len(problems)} problem(s):\n  - " + "\n  - ".join(problems))
        scenario_text = zf.read(SCENARIO_RESOURCE) if SCENARIO_RESOURCE in names else None
        stored = json.loads(zf.read(OVERRIDES_RESOURCE)) if OVERRIDES_RESOURCE in names else {}
    de = root.find("ssd:DefaultExperiment", NS)
    stop = float(de.get("stopTime")) if de is not None and de.get("stopTime") else None
    ordered = {r: comps[r] for r in ROLES}
    return (SystemDescription(ordered, connections=tuple(conns)), scenario_text, stop,
            stored)

