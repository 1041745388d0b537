"""Build MinimalTrack.fmu with pythonfmu, then give its Real variables their SI units.

pythonfmu 0.7's ``Real`` has no unit, and railcosim's interface check compares
units; so this script writes ``unit=`` on every Real, a ``UnitDefinitions`` block,
and empty output dependencies (no output depends on an input at the same instant:
straight track). ``python examples/minimal_track/build.py OUT_DIR [--no-units]``.
"""

from __future__ import annotations

import re
import sys
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
UNITS = {"k_rail": "N/m", "c_rail": "N.s/m", "s_station": "m",
         "kappa": "1/m", "dkappa_ds": "1/m2", "phi_se": "rad", "dphi_se_ds": "rad/m",
         "k_rail_L": "N/m", "k_rail_R": "N/m", "c_rail_L": "N.s/m", "c_rail_R": "N.s/m"}
BASE = {"m": 'm="1"', "N": 'kg="1" m="1" s="-2"', "N/m": 'kg="1" s="-2"',
        "N.s/m": 'kg="1" s="-1"', "1/m": 'm="-1"', "1/m2": 'm="-2"', "rad": 'rad="1"',
        "rad/m": 'rad="1" m="-1"', "m/s": 'm="1" s="-1"'}


def add_units(md: str) -> str:
    def unit(match: re.Match) -> str:
        base = re.sub(r"\[\d+\]$", "", match["name"])
        return match[0].replace("<Real", f'<Real unit="{UNITS[base]}"', 1)

    md = re.sub(r'<ScalarVariable[^>]*name="(?P<name>[^"]+)"[^>]*>\s*<Real', unit, md)
    defs = "".join(f'<Unit name="{u}"><BaseUnit {b}/></Unit>' for u, b in BASE.items())
    anchor = "<LogCategories>" if "<LogCategories>" in md else "<ModelVariables>"
    md = md.replace(anchor, f"<UnitDefinitions>{defs}</UnitDefinitions>{anchor}", 1)
    return re.sub(r'(<Unknown index="\d+")(\s*/>)', r'\1 dependencies=""\2', md)


def build(out_dir: Path, units: bool = True) -> Path:
    from pythonfmu.builder import FmuBuilder

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    # state handling: pythonfmu's default snapshot of the registered variables is the
    # whole state of this FMU (railcosim's master saves and restores it around steps)
    fmu = Path(FmuBuilder.build_FMU(HERE / "minimal_track.py", dest=out_dir,
                                    canGetAndSetFMUstate=True))
    if units:
        tmp = fmu.with_suffix(".tmp")
        with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zo:
            for item in zin.infolist():
                data = zin.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = add_units(data.decode()).encode()
                zo.writestr(item, data)
        tmp.replace(fmu)
    return fmu


if __name__ == "__main__":
    print(build(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("."),
                units="--no-units" not in sys.argv))
