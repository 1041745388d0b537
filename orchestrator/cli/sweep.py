"""``railcosim sweep``: a grid of runs of one scenario on Dask; parse, call, report.

Exit codes: 0 every run complete; 1 at least one run failed (each is a row with
its error in ``sweep.csv``); 2 bad input (scenario, ``--vary``, ``--set``,
``--workers`` with ``--scheduler``, an output folder that cannot be written),
reported before anything runs; 130 interrupted by Ctrl-C (the table holds the
runs that finished; the same command resumes). ``--study stability``
(``cli/sweep_stability.py``) keeps these codes, per point.
"""

from __future__ import annotations

import enum
import time
from pathlib import Path

import typer

from ..errors import RailcosimError
from .app import app
from .batch import check_cluster_options, execute_with_progress, print_totals
from .common import fail
from .common import parse_sets as parse_common_sets
from .output_check import output_dir
from .sweep_stability import stability_sweep

_fail = fail


def parse_sets(sets: list[str] | None) -> dict[str, str]:
    return parse_common_sets(sets, "run.t_end=auto")


class Study(enum.StrEnum):
    run = "run"
    stability = "stability"


@app.command()
def sweep(
    scenario: Path = typer.Argument(..., metavar="SCENARIO", help="scenario TOML file"),
    vary: list[str] = typer.Option(..., "--vary", metavar="KEY=V1,V2,...",
                                   help="key=v1,v2,... (a --set key, e.g. "
                                   "track.spiral=25ft,50ft); several --vary make a grid"),
    out: Path = typer.Option(..., "--out", "-o", metavar="DIR", help="output folder"),
    set_: list[str] = typer.Option(None, "--set", metavar="KEY=VALUE",
                                   help="fixed override: section.key=value"),
    workers: int = typer.Option(None, "--workers", metavar="N", help="local worker processes "
                                "(default: the machine's cores)"),
    scheduler: str = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                  help="address of an existing Dask "
                                  "scheduler, e.g. tcp://10.0.0.1:8786"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress output"),
    study: Study = typer.Option(Study.run, "--study", metavar="STUDY",
                                help="run: a co-simulation run per "
                                "point (default); stability: the vehicle's linear stability "
                                "on tangent track per point, both damper readings "
                                "(model.md §5)"),
    speeds: str = typer.Option(None, "--speeds", metavar="LOW..HIGH UNIT",
                               help="--study stability without a varied speed: the range "
                               "searched for the critical speed (default 20..250 mph)"),
    n_speeds: int = typer.Option(None, "--n-speeds", metavar="N",
                                 help="--study stability: grid points of --speeds (default 24)"),
    saturated: bool = typer.Option(False, "--saturated-tangent",
                                   help="--study stability: linearise the saturated creep "
                                   "law at the centred state instead of linear creep"),
    fmu_dir: Path = typer.Option(None, "--fmu-dir", metavar="DIR",
                                 help="--study stability: folder of the built FMUs (default "
                                 "build/fmus; only their parameter names are read)"),
) -> None:
    """Run a grid of scenario variants on Dask; one row per run in OUT/sweep.parquet/.csv
    (--study stability: one row per point in OUT/stability_sweep.parquet/.csv)."""
    from ..study.sweep_grid import build_grid  # deferred: scipy (via study.scenario)

    check_cluster_options(workers, scheduler)
    sets = parse_sets(set_)
    if study is Study.stability:
        stability_sweep(scenario, vary, out, sets, workers=workers, scheduler=scheduler,
                        quiet=quiet, speeds=speeds, n_speeds=n_speeds, saturated=saturated,
                        fmu_dir=fmu_dir)
        return
    given = [o for o, v in (("--speeds", speeds), ("--n-speeds", n_speeds),
                            ("--saturated-tangent", saturated or None), ("--fmu-dir", fmu_dir))
             if v is not None]
    if given:
        raise _fail(f"{', '.join(given)}: option(s) of --study stability (this is --study run)")
    try:
        tasks = build_grid(scenario, vary, out, sets)
        output_dir(out, "--out")
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc
    t0 = time.perf_counter()
    records = execute_with_progress(tasks, out, table="sweep", workers=workers,
                                    scheduler=scheduler, quiet=quiet)
    print_totals(records, time.perf_counter() - t0)
    typer.echo(f"table: {out / 'sweep.parquet'}, {out / 'sweep.csv'}; runs in {out / 'runs'}/")
    if any(r["status"] != "ok" for r in records):
        raise typer.Exit(1)
