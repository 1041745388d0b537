"""An SSP package as an fmu-manipulation-toolbox container description (JSON), with its parameters.

    python tests/host/fmucontainer_host.py SYSTEM.ssp OUT_DIR [--output ROLE.VAR ...]
    fmucontainer -container OUT_DIR/system.json:0.0005 -fmu-directory OUT_DIR

fmu-manipulation-toolbox 2.0 reads an ``.ssp`` (``fmucontainer -container
system.ssp``) for its components and connections only: its SSD reader
(``assembly.SSDParser``) skips ``ParameterBindings``, so every FMU starts from its
own defaults, and it exposes no output. Its JSON description carries both:
``"start"`` (a start value per FMU variable, set before initialisation) and
``"output"``. This script writes that JSON from the package alone (the FMUs, the
SSD's connections and the SSVs' values; it imports nothing from railcosim) and
extracts the FMUs beside it, so the container runs the scenario's parameters.
"""

from __future__ import annotations

import argparse
import json
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


def _value(node: ET.Element) -> object:
    kind, text = node.tag.split("}")[-1], node.get("value", "")
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        return text.strip().lower() in ("true", "1")
    return text


def exposed_name(item: str) -> str:
    """The container's name for ``ROLE.VAR`` (``wheelrail.Y_R[1]`` -> ``wheelrail_Y_R_1``:
    fmpy reads a bracket as an array element and would merge the outputs, and the
    container already names its internal links ``role.VAR``)."""
    return item.replace(".", "_").replace("[", "_").replace("]", "")


def description(ssp: Path, out_dir: Path, outputs: list[str], step_s: float) -> Path:
    """Write ``out_dir/system.json`` and the package's FMUs into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(ssp) as zf:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
        fmu_of: dict[str, str] = {}
        start: list[list[object]] = []
        for comp in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
            name, source = comp.get("name", ""), comp.get("source", "")
            fmu_of[name] = Path(source).name
            (out_dir / fmu_of[name]).write_bytes(zf.read(source))
            for binding in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
                src = binding.get("source")
                sets = ([ET.fromstring(zf.read(src))] if src else
                        binding.findall("ssd:ParameterValues/ssv:ParameterSet", NS))
                for ps in sets:
                    for p in ps.iterfind("ssv:Parameters/ssv:Parameter", NS):
                        start.append([fmu_of[name], p.get("name"), _value(next(iter(p)))])
        links = [[fmu_of[c.get("startElement")], c.get("startConnector"),
                  fmu_of[c.get("endElement")], c.get("endConnector")]
                 for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)]
    exposed = []
    for item in outputs:
        role, var = item.split(".", 1)
        exposed.append([fmu_of[role], var, exposed_name(item)])
    desc = {"name": "system.fmu", "step_size": step_s, "auto_link": False,
            "auto_input": False, "auto_output": False, "auto_parameter": False,
            "fmu": sorted(set(fmu_of.values())), "link": links, "output": exposed,
            "start": start}
    path = out_dir / "system.json"
    path.write_text(json.dumps(desc, indent=1))
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ssp", type=Path)
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--output", nargs="*", default=[], help="ROLE.VAR to expose")
    ap.add_argument("--step", type=float, default=0.5e-3)
    args = ap.parse_args(argv)
    print(description(args.ssp, args.out_dir, args.output, args.step))
    return 0


if __name__ == "__main__":
    sys.exit(main())
