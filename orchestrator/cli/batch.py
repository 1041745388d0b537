"""Batch execution for the CLI: cluster options, the per-run progress display and the
totals line, shared by ``railcosim sweep`` (both studies) and ``railcosim reproduce``."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path

import typer

from ..errors import ClusterError
from ..interrupt import EXIT_INTERRUPTED, SigintGuard
from .common import fail, say


def check_cluster_options(workers: int | None, scheduler: str | None) -> None:
    if workers is not None and scheduler:
        raise fail("give --workers (a local cluster) or --scheduler (an existing one), "
                    "not both")
    if workers is not None and workers < 1:
        raise fail(f"--workers {workers}: allowed >= 1")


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
    from rich.progress import (  # deferred: rich.progress (a TTY's bar only)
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


def start_line(quiet: bool):
    """``on_start(n)`` for ``sweep.execute``: one line as soon as the cluster is there
    (a run takes a minute or more; a batch said nothing until the first one ended)."""
    if quiet:
        return None
    return lambda n: typer.echo(f"{n} run(s) started; a line as each one finishes")


def print_totals(records: list[dict], elapsed_s: float) -> None:
    # deferred: study.sweep (numpy, the result files), off every command's start-up
    # (railcosim --help)
    from ..study.sweep import summarize_records

    s = summarize_records(records)
    typer.echo(f"{s['ok']} of {s['total']} run(s) complete, {s['failed']} failed, "
               f"{s['resumed']} kept from an earlier invocation; sum of run wall times "
               f"{s['run_wall_time_s']:.1f} s; total wall time {elapsed_s:.1f} s")
    if s["worker_died"]:
        say(f"worker died running: {', '.join(s['worker_died'])} "
            "(retried once, then recorded as failed)")


def execute_with_progress(tasks: list, out: Path, *, table: str, workers: int | None,
                          scheduler: str | None, quiet: bool, run_fn=None,
                          folder: str = "runs") -> list[dict]:
    """``sweep.execute`` with the progress display; Ctrl-C exits 130 (the table holds
    what finished; the same command resumes); a scheduler that does not answer exits 2."""
    from ..study.sweep import BatchInterrupted, execute  # deferred: as in print_totals

    try:
        with SigintGuard(), progress_display(len(tasks), quiet) as on_record:
            return execute(tasks, out, table=table, workers=workers, scheduler=scheduler,
                           run_fn=run_fn, on_record=on_record, on_start=start_line(quiet))
    except BatchInterrupted as exc:
        raise fail(str(exc), EXIT_INTERRUPTED) from None
    except ClusterError as exc:
        raise fail(str(exc)) from None
    except KeyboardInterrupt:
        raise fail("interrupted twice: stopped at once; finished runs are in "
                    f"{out / folder}/; the same command resumes", EXIT_INTERRUPTED) from None
