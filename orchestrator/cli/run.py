"""``railcosim run`` and ``railcosim demo``: parse, call :func:`run_scenario`, write, report.

Exit codes: 0 complete run; 1 the run failed part-way (everything recorded so
far is written, ``summary.json`` has ``complete: false``); 2 bad input
(scenario file, ``--set``, an output folder that cannot be written, missing FMU,
interface check, engine not available); 130 interrupted by Ctrl-C (the first
stops the run after the current step and writes what it has, with
``complete: false``; a second stops at once).
"""

from __future__ import annotations

import atexit
import enum
import shutil
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import typer
from rich.console import Console
from rich.progress import BarColumn, TextColumn
from rich.progress import Progress as RichProgress
from rich.table import Table

from railcosim.fmus.common.units import LBF

from .. import interrupt
from ..engines.registry import DEFAULT_ENGINE, ENGINES, help_text
from ..errors import RailcosimError, ScenarioError
from ..study.locations import paper_dir
from .app import app
from .common import fail, parse_sets, say
from .fmus import build_if_missing
from .output_check import output_dir

DEMO_SCENARIO = "conventional_new_aar.toml"  #: in the paper's scenarios (study/locations.py)
#: The paper's values for the demo case (targets_tables_3_4.csv): lb and ft*lb/ft.
PAPER_DEMO = {"lateral_force_steady": 4520.0, "lateral_force_peak": 5270.0,
              "work_steady": 87.0, "work_peak": 93.0}


#: ``--engine``'s choices: the registry's engines (orchestrator/engines/registry.py)
Engine = enum.StrEnum("Engine", {name: name for name in ENGINES})
ENGINE_HELP = (f"the engine (default: the scenario's [run] engine, else {DEFAULT_ENGINE}): "
               + help_text())


_fail = fail


def _run(scenario_path: Path, sets: list[str], out: Path, engine: Engine | None, quiet: bool,
         plots: bool):
    """Load, check the output folder, run under a SIGINT guard, write; see :func:`run`."""
    # deferred: numba and scipy (the FMU model modules the parameter tables import), fmpy
    # and numpy (the master's observers, the result files), which every command's
    # start-up would pay
    from ..cosim.observers import Progress, ProgressLines  # deferred: as above
    from ..exchange.ssp_run import load_ssp_run  # deferred: as above
    from ..report.results import clear_results, write_results  # deferred: as above
    from ..study.runner import run_scenario  # deferred: as above
    from ..study.scenario import load_scenario  # deferred: as above

    overrides = parse_sets(sets, "vehicle.speed='40 ft/s'")
    system = None
    try:
        if scenario_path.suffix.lower() == ".ssp":  # an SSP package (railcosim export-ssp)
            workdir = Path(tempfile.mkdtemp(prefix="railcosim_ssp_"))
            atexit.register(shutil.rmtree, workdir, True)
            sc, system = load_ssp_run(scenario_path, overrides, workdir)
        else:
            sc = load_scenario(scenario_path, overrides)
        output_dir(out, "--out")
        clear_results(out)
    except ScenarioError as exc:
        raise _fail(str(exc)) from exc
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc
    except OSError as exc:
        raise _fail(f"--out {out}: cannot write there: {exc.strerror or exc}") from exc
    entry = ENGINES[engine.value if engine is not None else sc.default_engine]
    observers = []
    progress = None
    if not quiet and sys.stderr.isatty():
        progress = RichProgress(TextColumn("[bold]{task.description}"), BarColumn(),
                                TextColumn("t = {task.completed:.3f} / {task.total:.3f} s"),
                                TextColumn("RTF {task.fields[rtf]:.2f}"), transient=True)
        task = progress.add_task(sc.name, total=sc.t_end_s, rtf=0.0)
        observers.append(Progress(sc.t_end_s, lambda t, _e, rtf: progress.update(
            task, completed=t, rtf=rtf)))
        if entry.reports_time:  # the engine reports its own time via on_time
            observers.append(SimpleNamespace(on_time=_bar_time(progress, task)))
    elif not quiet:
        observers.append(ProgressLines(sc.name, sc.t_end_s,
                                       lambda line: typer.echo(line, err=True)))
    with interrupt.SigintGuard():  # a Ctrl-C while writing waits for the files to be complete
        if interrupt.requested():  # Ctrl-C while loading: nothing to run
            raise _fail("interrupted before the run started; nothing was written",
                        interrupt.EXIT_INTERRUPTED)
        try:
            if progress is not None:
                with progress:
                    result = run_scenario(sc, engine=entry.name, observers=observers,
                                          system=system)
            else:
                result = run_scenario(sc, engine=entry.name, observers=observers, system=system)
        except RailcosimError as exc:
            raise _fail(str(exc)) from exc
        try:
            write_results(result, out, plots=plots)
        except OSError as exc:
            raise _fail(f"--out {out}: cannot write the results: {exc}", 1) from exc
    return result


def _bar_time(progress, task):
    """``on_time(t_s)`` for the bar: the engine's own time and the real-time factor
    since the first report (the engines that report their own time)."""
    wall0: list[float] = []

    def on_time(t: float) -> None:
        now = time.perf_counter()
        if not wall0:
            wall0[:] = [now, t]
        rtf = (t - wall0[1]) / (now - wall0[0]) if now > wall0[0] else 0.0
        progress.update(task, completed=t, rtf=rtf)
    return on_time


def _report(result, out: Path, table_shown: bool = False) -> None:
    """The run's summary lines; after ``demo``'s table (``table_shown``, which holds the
    step counts, wall time and the leading outer wheel's values) only what it lacks."""
    from ..report.results import STEADY_WINDOW_S  # deferred: numpy, as in _run

    s = result.summary
    st = s["steps"]
    if table_shown:
        typer.echo(f"results in {out}/")
    else:
        typer.echo(f"{s['scenario']}: {'complete' if s['complete'] else 'INCOMPLETE'}; "
                   f"{st['accepted']} steps accepted, {st['rejected']} rejected, "
                   f"{st['mode_changes']} mode changes; wall {s['wall_time_s']:.1f} s, "
                   f"real-time factor {s['real_time_factor']:.2f}; results in {out}/")
    lo = s["leading_outer_wheel"]
    if lo["lateral_force_peak_N"] is not None:
        def fmt(v: float | None, unit: str) -> str:
            return "n/a" if v is None else f"{v:.4g} {unit}"
        span = float(s.get("t_reached_s", s["t_end_s"]))
        short = span < STEADY_WINDOW_S
        unsteady = short or not s["complete"]
        steady = (f"mean over the {span:.3g} s run" if short else
                  f"mean over {STEADY_WINDOW_S:g} s before t = {span:.4g} s" if unsteady
                  else "steady")
        if not table_shown:
            typer.echo(f"  leading outer wheel: lateral force {steady} "
                       f"{fmt(lo['lateral_force_steady_N'], 'N')}, peak "
                       f"{fmt(lo['lateral_force_peak_N'], 'N')} at "
                       f"{fmt(lo['lateral_force_peak_time_s'], 's')}; work {steady} "
                       f"{fmt(lo['work_steady_J_per_m'], 'J/m')}, peak "
                       f"{fmt(lo['work_peak_J_per_m'], 'J/m')}")
        if unsteady:
            why = (f"the run is shorter than the {STEADY_WINDOW_S:g} s steady window" if short
                   else "the run stopped early")
            typer.echo(f"  note: {why}, so these means are not a steady state (summary.json's "
                       "*_steady values are the same means)")
    if result.interrupted:
        return
    if not result.complete:
        say(f"run failed: {result.error}")


def _finish(result, out: Path) -> None:
    """Exit 130 after a Ctrl-C (partial results written), 1 after a failed run."""
    if result.interrupted:
        raise _fail(f"{result.error}; partial results in {out}/", interrupt.EXIT_INTERRUPTED)
    if interrupt.requested():
        raise _fail(f"interrupted after the run ended; results complete in {out}/",
                    interrupt.EXIT_INTERRUPTED)
    if not result.complete:
        raise typer.Exit(1)


def _second_interrupt() -> typer.Exit:
    """A ``KeyboardInterrupt`` escaped: a second Ctrl-C, or one before the guard was set."""
    if interrupt.requested():
        return _fail("interrupted twice: stopped at once, results not written",
                     interrupt.EXIT_INTERRUPTED)
    return _fail("interrupted before the run started; nothing was written",
                 interrupt.EXIT_INTERRUPTED)


@app.command()
def run(
    scenario: Path = typer.Argument(..., metavar="SCENARIO",
                                    help="scenario TOML file, or an SSP package "
                                    "(.ssp, from railcosim export-ssp)"),
    out: Path = typer.Option(..., "--out", "-o", metavar="DIR", help="output folder"),
    set_: list[str] = typer.Option(None, "--set", metavar="KEY=VALUE",
                                   help="override: section.key=value "
                                   "(TOML value; quantities as strings with units)"),
    engine: Engine = typer.Option(None, "--engine", metavar="ENGINE",
                                  help=ENGINE_HELP),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
    plots: bool = typer.Option(True, "--plots/--no-plots", help="write PNG plots"),
) -> None:
    """Run one scenario; writes timeseries.parquet, summary.json, events.json, plots."""
    try:
        with interrupt.SigintGuard():  # from the start: a Ctrl-C while loading also stops cleanly
            result = _run(scenario, set_, out, engine, quiet, plots)
    except KeyboardInterrupt:
        raise _second_interrupt() from None
    _report(result, out)
    _finish(result, out)


def demo_table(summary: dict):
    """A rich table: our values (SI and the paper's units) beside the paper's."""
    lo = summary["leading_outer_wheel"]
    table = Table(title=f"{summary['scenario']}: leading outer wheel, lateral force and "
                  "contact work")
    for col in ("quantity", "railcosim (SI)", "railcosim (US)", "paper (US)", "ratio"):
        table.add_column(col, justify="right" if col != "quantity" else "left", no_wrap=True)
    rows = (("force, steady", lo["lateral_force_steady_N"], "N", "lb",
             PAPER_DEMO["lateral_force_steady"]),
            ("force, peak", lo["lateral_force_peak_N"], "N", "lb",
             PAPER_DEMO["lateral_force_peak"]),
            ("work, steady", lo["work_steady_J_per_m"], "J/m", "ft*lb/ft",
             PAPER_DEMO["work_steady"]),
            ("work, peak", lo["work_peak_J_per_m"], "J/m", "ft*lb/ft",
             PAPER_DEMO["work_peak"]))
    for name, si, si_unit, unit, paper in rows:
        if si is None:
            table.add_row(name, "n/a", "n/a", f"{paper:g} {unit}", "")
            continue
        ours = si / LBF
        table.add_row(name, f"{si:.4g} {si_unit}", f"{ours:.4g} {unit}", f"{paper:g} {unit}",
                      f"{ours / paper:.2f}")
    st = summary["steps"]
    table.caption = (f"{st['accepted']} steps, {st['rejected']} rejected, "
                     f"{st['mode_changes']} mode changes; wall {summary['wall_time_s']:.1f} s, "
                     f"RTF {summary['real_time_factor']:.2f}"
                     + ("" if summary["complete"] else f"; INCOMPLETE: {summary['error']}"))
    return table


@app.command()
def demo(
    out: Path = typer.Option(Path("results/demo"), "--out", "-o", metavar="DIR",
                             help="output folder"),
    set_: list[str] = typer.Option(None, "--set", metavar="KEY=VALUE",
                                   help="override: section.key=value"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
) -> None:
    """Run the paper's conventional / new AAR / 10 deg case and compare with the paper."""
    path = paper_dir() / DEMO_SCENARIO
    build_if_missing()

    try:
        with interrupt.SigintGuard():
            result = _run(path, set_, out, None, quiet, True)
    except KeyboardInterrupt:
        raise _second_interrupt() from None
    Console().print(demo_table(result.summary))
    _report(result, out, table_shown=True)
    _finish(result, out)
