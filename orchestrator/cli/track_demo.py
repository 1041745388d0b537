"""``railcosim track-demo``: Track.fmu driven through the paper's spiral.

Every column is SI (t [s], s [m], kappa [1/m], R [m], phi_se [rad], cant [m]);
the paper's units appear only in the title, beside the paper's own inputs
(45 ft/s, 150 ft spiral, 10 deg curve, 6 in cant). Exit codes: 0 table printed;
2 the FMU cannot be loaded or refuses its parameters (a user mistake: wrong
file, unbuilt FMU).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from railcosim.fmus.common.units import FT

from ..errors import RailcosimError
from .app import app
from .common import fail

#: The table's columns, SI (rich would read "[s]" as markup: they are escaped when added).
COLUMNS = ("t [s]", "s [m]", "kappa [1/m]", "R [m]", "phi_se [rad]", "cant [m]")


@app.command("track-demo")
def track_demo(
    fmu: Path = typer.Option(Path("build/fmus/Track.fmu"), metavar="FILE",
                             help="Track FMU to drive"),
) -> None:
    """Drive Track.fmu at 45 ft/s through the 150 ft spiral into the 10 deg curve."""
    from rich.console import Console  # deferred: rich (not loaded by --help otherwise)
    from rich.markup import escape  # deferred: rich
    from rich.table import Table  # deferred: rich

    from ..cosim.fmu_instance import FmuInstance  # deferred: the master's modules (cli/fmus.py)

    speed, h, t_end = 45.0 * FT, 5.0e-4, 4.0
    params = {"tangent_length": 10.0, "spiral_length": 150 * FT, "curve_degrees": 10.0,
              "curve_length": 100.0}
    # stations relative to the leading wheelset: wheelsets, trucks, carbody (Table 1)
    b, l_s = 3.75 * FT, 23.75 * FT
    offsets = -np.array([0.0, 2 * b, 2 * l_s, 2 * l_s + 2 * b, b, 2 * l_s + b, l_s + b])
    table = Table(title=escape(f"Track.fmu: leading wheelset through the spiral at "
                               f"{speed:.3f} m/s (45 ft/s), {150 * FT:.2f} m (150 ft) "
                               "spiral into a 10 deg curve"))
    for col in COLUMNS:
        table.add_column(escape(col), justify="right")
    try:
        with FmuInstance(fmu, "track") as track:
            track.setup(params)
            spacing = float(np.atleast_1d(track.get("contact_spacing"))[0])
            n = int(round(t_end / h))
            for k in range(n + 1):
                t = k * h
                track.set("s_station", params["tangent_length"] + speed * t + offsets)
                if k % 400 == 0:
                    kappa = track.get("kappa")[0]
                    phi = track.get("phi_se")[0]
                    radius = f"{1 / kappa:.1f}" if kappa > 1e-9 else "inf"
                    table.add_row(f"{t:.2f}", f"{track.get('s_station')[0]:.2f}",
                                  f"{kappa:.3e}", radius, f"{phi:.4f}",
                                  f"{np.sin(phi) * spacing:.4f}")
                if k < n:
                    track.do_step(t, h)
    except RailcosimError as exc:
        raise fail(str(exc)) from exc
    Console().print(table)
