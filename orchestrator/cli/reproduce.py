"""``railcosim reproduce``: every run of ``scenarios/paper/`` on Dask, then the report.

Exit codes: 0 every run complete (missed targets are reported, not an error);
1 at least one run failed (named in the report with its error); 2 bad input
(a paper scenario that does not load, an ``--only`` that matches nothing,
``--workers`` with ``--scheduler``, an output folder that cannot be written);
130 interrupted by Ctrl-C (``runs.csv`` holds the runs that finished; the same
command resumes). ``--report-only`` on a folder without any run exits 2.
The score line counts only the published numbers that were compared (a
partial ``--only`` run says how many of the 24 had no run).
"""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import RailcosimError
from ..interrupt import EXIT_INTERRUPTED, SigintGuard
from .app import app
from .batch import check_cluster_options, print_totals, progress_display, start_line
from .common import fail as _fail
from .fmus import build_if_missing
from .output_check import output_dir


@app.command()
def reproduce(
    out: Path = typer.Option(Path("results/reproduce"), "--out", "-o", metavar="DIR",
                             help="output folder"),
    workers: int = typer.Option(None, "--workers", metavar="N", help="local worker processes "
                                "(default: the machine's cores)"),
    scheduler: str = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                  help="address of an existing Dask scheduler"),
    only: list[str] = typer.Option(None, "--only", metavar="GLOB",
                                   help="glob on scenario names, e.g. "
                                   "'conventional_*' (repeat or comma-separate)"),
    report_only: bool = typer.Option(False, "--report-only", help="rewrite the report from "
                                     "the runs already in OUT; run nothing"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress output"),
) -> None:
    """Run the paper's studies and write OUT/report.md and OUT/report.html."""
    # deferred: numpy (report), dask (study), off every command's start-up (railcosim --help)
    from ..report.document import write_report
    from ..report.scoring import (  # deferred: as above
        collect_runs,
        main_values,
        n_published,
        score,
        score_sentence,
        target_rows,
    )
    from ..study.locations import paper_dir  # deferred: as above
    from ..study.reproduce import read_meta, select  # deferred: as above
    from ..study.reproduce import reproduce as run_all  # deferred: as above
    from ..study.sweep import BatchInterrupted  # deferred: as above

    check_cluster_options(workers, scheduler)
    if report_only and not collect_runs(out):
        raise _fail(f"--report-only: no results in {out} (no {out / 'runs'}/<run>/ folder); "
                    f"run `railcosim reproduce --out {out}` first")
    try:
        output_dir(out, "--out")
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc

    def scored() -> str:
        rows = target_rows(main_values(runs := collect_runs(out)))
        passed, compared, _ = score(rows, runs)
        return score_sentence(passed, compared, n_published(rows))

    if report_only:
        md, page = write_report(out, meta=read_meta(out))
        typer.echo(scored())
        typer.echo(f"report: {md}, {page}")
        return
    try:
        n = len(select(paper_dir(), only))
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc
    build_if_missing()
    try:
        with SigintGuard(), progress_display(n, quiet) as on_record:
            rep = run_all(out, workers=workers, scheduler=scheduler, only=only,
                          on_record=on_record, on_start=start_line(quiet))
    except BatchInterrupted as exc:
        raise _fail(str(exc), EXIT_INTERRUPTED) from None
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc
    except KeyboardInterrupt:
        raise _fail("interrupted twice: stopped at once; finished runs are in "
                    f"{out / 'runs'}/; the same command resumes", EXIT_INTERRUPTED) from None
    typer.echo("wall time per run:")
    for r in rep.records:
        wall = r.get("wall_time_s")
        typer.echo(f"  {r['run_id']:<28} {'—' if wall is None else f'{wall:8.1f} s'}  "
                   f"{r['status']}" + (" (kept)" if r.get("resumed") else ""))
    print_totals(rep.records, rep.elapsed_s)
    typer.echo(scored())
    typer.echo(f"report: {rep.report_md}, {rep.report_html}")
    if any(r["status"] != "ok" for r in rep.records):
        raise typer.Exit(1)
