"""``railcosim track-demo``: Track.fmu driven through the paper's spiral."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from railcosim.fmus.common.units import FT, IN

from .app import app


@app.command("track-demo")
def track_demo(
    fmu: Path = typer.Option(Path("build/fmus/Track.fmu"), help="Track FMU to drive"),
) -> None:
    """Drive Track.fmu at 45 ft/s through the 150 ft spiral into the 10 deg curve."""
    from rich.console import Console
    from rich.table import Table

    from ..engine.fmu_instance import FmuInstance
    from ..errors import RailcosimError

    speed, h, t_end = 45.0 * FT, 5.0e-4, 4.0
    params = {"tangent_length": 10.0, "spiral_length": 150 * FT, "curve_degrees": 10.0,
              "curve_length": 100.0}
    # stations relative to the leading wheelset: wheelsets, trucks, carbody (Table 1)
    b, l_s = 3.75 * FT, 23.75 * FT
    offsets = -np.array([0.0, 2 * b, 2 * l_s, 2 * l_s + 2 * b, b, 2 * l_s + b, l_s + b])
    table = Table(title="Track.fmu: leading wheelset through the spiral (45 ft/s, 10 deg, "
                  "6 in)")
    for col in ("t [s]", "s [m]", "kappa [1/m]", "R [ft]", "phi_se [rad]", "cant [in]"):
        table.add_column(col, justify="right")
    try:
        with FmuInstance(fmu, "track") as track:
            track.setup(params)
            n = int(round(t_end / h))
            for k in range(n + 1):
                t = k * h
                track.set("s_station", params["tangent_length"] + speed * t + offsets)
                if k % 400 == 0:
                    kappa = track.get("kappa")[0]
                    phi = track.get("phi_se")[0]
                    radius = f"{1 / kappa / FT:.0f}" if kappa > 1e-9 else "inf"
                    table.add_row(f"{t:.2f}", f"{track.get('s_station')[0]:.2f}",
                                  f"{kappa:.3e}", radius, f"{phi:.4f}",
                                  f"{np.sin(phi) * 2 * 2.32 * FT / IN:.2f}")
                if k < n:
                    track.do_step(t, h)
    except RailcosimError as exc:
        typer.echo(f"railcosim track-demo: {exc}", err=True)
        raise typer.Exit(1) from exc
    Console().print(table)
