"""``railcosim sweep``: a grid of runs of one scenario on Dask; parse, call, report.

Exit codes: 0 every run complete; 1 at least one run failed (each is a row with
its error in ``sweep.csv``); 2 bad input (scenario, ``--vary``, ``--set``,
``--workers`` with ``--scheduler``, an output folder that cannot be written),
reported before anything runs; 130 interrupted by Ctrl-C (the table holds the
runs that finished; the same command resumes).
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path

import typer

from ..interrupt import EXIT_INTERRUPTED, SigintGuard
from .app import app
from .common import fail
from .common import parse_sets as parse_common_sets

_fail = fail


def parse_sets(sets: list[str] | None) -> dict[str, str]:
    return parse_common_sets(sets, "run.t_end=auto")


def check_cluster_options(workers: int | None, scheduler: str | None) -> None:
    if workers is not None and scheduler:
        raise _fail("give --workers (a local cluster) or --scheduler (an existing one), "
                    "not both")
    if workers is not None and workers < 1:
        raise _fail(f"--workers {workers}: allowed >= 1")


def line(rec: dict, done: int, total: int) -> str:
    wall = rec.get("wall_time_s")
    wall_text = "—" if wall is None else f"{wall:.1f} s"
    tail = " (kept from an earlier run)" if rec.get("resumed") else ""
    err = f": {rec['error'].splitlines()[0][:160]}" if rec.get("error") else ""
    return f"[{done}/{total}] {rec['run_id']}: {rec['status']}, {wall_text}{tail}{err}"


@contextmanager
def progress_display(total: int, quiet: bool):
    """``on_record`` callback: a rich bar on a TTY, else one plain line per finished run."""
    if quiet:
        yield None
        return
    if not sys.stderr.isatty():
        yield lambda rec, done, n: typer.echo(line(rec, done, n))
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    with Progress(TextColumn("[bold]runs"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), transient=True) as progress:
        task = progress.add_task("runs", total=total)

        def on_record(rec: dict, done: int, n: int) -> None:
            progress.console.print(line(rec, done, n), markup=False, highlight=False)
            progress.update(task, completed=done)
        yield on_record


def print_totals(records: list[dict], elapsed_s: float) -> None:
    from ..study.sweep import summarize_records

    s = summarize_records(records)
    typer.echo(f"{s['ok']} of {s['total']} run(s) complete, {s['failed']} failed, "
               f"{s['resumed']} kept from an earlier invocation; sum of run wall times "
               f"{s['run_wall_time_s']:.1f} s; total wall time {elapsed_s:.1f} s")
    if s["worker_died"]:
        typer.echo(f"railcosim: worker died running: {', '.join(s['worker_died'])} "
                   "(retried once, then recorded as failed)", err=True)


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
) -> None:
    """Run a grid of scenario variants on Dask; one row per run in OUT/sweep.parquet/.csv."""
    import time

    from ..errors import RailcosimError
    from ..study.sweep import BatchInterrupted, build_grid, execute
    from .output_check import output_dir

    check_cluster_options(workers, scheduler)
    sets = parse_sets(set_)
    try:
        tasks = build_grid(scenario, vary, out, sets)
        output_dir(out, "--out")
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc
    t0 = time.perf_counter()
    try:
        with SigintGuard(), progress_display(len(tasks), quiet) as on_record:
            records = execute(tasks, out, table="sweep", workers=workers, scheduler=scheduler,
                              on_record=on_record)
    except BatchInterrupted as exc:
        raise _fail(str(exc), EXIT_INTERRUPTED) from None
    except KeyboardInterrupt:
        raise _fail("interrupted twice: stopped at once; finished runs are in "
                    f"{out / 'runs'}/; the same command resumes", EXIT_INTERRUPTED) from None
    print_totals(records, time.perf_counter() - t0)
    typer.echo(f"table: {out / 'sweep.parquet'}, {out / 'sweep.csv'}; runs in {out / 'runs'}/")
    if any(r["status"] != "ok" for r in records):
        raise typer.Exit(1)
