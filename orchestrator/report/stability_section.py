"""The reproduce report's stability section: the six vehicles' linear critical speeds.

:func:`~railcosim.orchestrator.study.reproduce.write_stability` (called by
``railcosim reproduce`` after the runs) computes them on tangent track with the
paper's reading of the yaw friction damper (removed, docs/model.md §5.6), 20 … 250
mph, and writes ``OUT/stability_vehicles.json`` (:data:`FILE`);
:func:`stability_blocks` turns that file into the report's blocks (a paragraph
saying how to make it when it is absent).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from railcosim.fmus.common.units import MPH

from .blocks import Heading, Para, Table

FILE = "stability_vehicles.json"
READING = "damper_removed"


def _speed(v: dict) -> str:
    if v.get("error"):
        return "failed: " + v["error"]
    if v.get("critical_speed_m_s") is None:
        return "below 20 mph" if v.get("unstable_at_every_speed") else "above 250 mph"
    vc = v["critical_speed_m_s"]
    return f"{vc:.2f} m/s ({vc / MPH:.1f} mph)"


def stability_blocks(out_dir: Path) -> list[Any]:
    """The report's section from ``OUT/stability_vehicles.json``."""
    blocks: list[Any] = [Heading("Linear stability on tangent track")]
    path = Path(out_dir) / FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        blocks.append(Para(f"Not computed ({FILE} absent): `railcosim reproduce` writes it "
                           "after the runs; `railcosim stability SCENARIO` analyses one "
                           "vehicle."))
        return blocks
    lo, hi = data["speeds_m_s"]
    blocks.append(Para(
        "The paper chose Table 1's stiffnesses so that the six vehicles have identical "
        "linear stability. Linearisation of the reference model about centred running "
        "(model.md §5): linear creep, the yaw friction damper **removed** (the paper's "
        f"'linear' reading, model.md §5.6), {data['n_speeds']} speeds from {lo / MPH:.0f} to "
        f"{hi / MPH:.0f} mph, critical speed refined to 0.01 m/s "
        f"({data['wall_time_s']:.0f} s of computation)."))
    rows = []
    for name, v in data["vehicles"].items():
        f = v.get("frequency_Hz")
        rows.append([name, _speed(v), "—" if f is None else f"{f:.2f}", v.get("mode") or "—"])
    blocks.append(Table(["vehicle", "critical speed", "frequency [Hz]",
                         "mode (kinetic-energy shares)"], rows))
    return blocks
