"""``railcosim sweep --study stability``: parse, validate, run the points, print the table.

The study itself is ``sweep_stability.py`` (model.md §5); exit codes as ``railcosim
sweep``: 0 every point analysed, 1 a point failed (its row holds the error), 2 bad
input before anything runs, 130 interrupted.
"""

from __future__ import annotations

import time
from pathlib import Path

import typer

from ..errors import RailcosimError
from .batch import execute_with_progress, print_totals
from .common import fail
from .output_check import output_dir


def stability_sweep(scenario: Path, vary: list[str], out: Path, sets: dict[str, str], *,
                    workers: int | None, scheduler: str | None, quiet: bool,
                    speeds: str | None, n_speeds: int | None, saturated: bool,
                    fmu_dir: Path | None) -> None:
    """The command's body for ``--study stability`` (options as ``railcosim sweep``'s)."""
    # deferred: scipy (study.scenario and the stability study import it)
    from ..study.scenario import load_scenario
    from ..study.sweep_stability import (
        DEFAULT_N_SPEEDS,
        DEFAULT_SPEEDS,
        POINTS,
        SPEED_KEY,
        TABLE,
        build_stability_grid,
        make_study,
        run_function,
        table_lines,
        table_paths,
    )

    try:
        study = make_study(speeds or DEFAULT_SPEEDS, n_speeds or DEFAULT_N_SPEEDS,
                           saturated=saturated, fmu_dir=fmu_dir)
        tasks = build_stability_grid(scenario, vary, out, sets, study)
        output_dir(out, "--out")
    except RailcosimError as exc:
        raise fail(str(exc)) from exc
    varies_speed = any(dict(t.params).get(SPEED_KEY) for t in tasks)
    if varies_speed and (speeds is not None or n_speeds is not None):
        raise fail("--speeds/--n-speeds give the range searched for the critical speed when "
                   "the speed is not varied; this sweep varies vehicle.speed: leave them out")
    layout = load_scenario(scenario, sets).track.layout
    if layout != "tangent":
        typer.echo(f"note: the scenario's {layout} track is not used: each point linearises "
                   "about centred running on tangent track (the scenario gives the vehicle, "
                   "the profile pair and the rails), as `railcosim stability` does")
    if not varies_speed:
        typer.echo(f"each point: critical speed over {study.speeds_m_s[0]:.2f} .. "
                   f"{study.speeds_m_s[-1]:.2f} m/s ({len(study.speeds_m_s)} speeds)")
    t0 = time.perf_counter()
    records = execute_with_progress(tasks, out, table=TABLE, workers=workers,
                                    scheduler=scheduler, quiet=quiet,
                                    run_fn=run_function(study), folder=POINTS)
    for line in table_lines(records):
        typer.echo(line)
    print_totals(records, time.perf_counter() - t0)
    parquet, csv = table_paths(out)
    typer.echo(f"table: {parquet}, {csv}; points in {out / POINTS}/")
    if any(r["status"] != "ok" for r in records):
        raise typer.Exit(1)
