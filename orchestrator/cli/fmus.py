"""``railcosim build`` and ``railcosim validate``."""

from __future__ import annotations

from pathlib import Path

import typer

from railcosim.fmus.buildtools.fmu_validate import validate as validate_one
from railcosim.fmus.buildtools.fmu_validate import verdict_text

from ..errors import RailcosimError
from .app import app
from .common import fail
from .output_check import output_dir, output_file

DEFAULT_FMU_DIR = Path("build/fmus")


@app.command()
def build(
    fmu: list[str] = typer.Argument(None, metavar="FMU",
                                    help="FMU identifiers (default: all)"),
    out: Path = typer.Option(DEFAULT_FMU_DIR, "--out", "-o", metavar="DIR",
                             help="destination folder"),
) -> None:
    """Build the FMUs (Track, TrackIrregular, WheelRail, Vehicle) into build/fmus/."""
    # deferred: the build tools (registry, runtime, XML writer) and the FMU unpacker,
    # which would add about 0.4 s (load 10) to every start-up, `railcosim --help` too
    from railcosim.fmus.buildtools import fmu_build

    from ..cosim.fmu_unpack import remove_stale_unpacked  # deferred: as above

    try:
        output_dir(out, "--out")
        paths = fmu_build.build_all(out, fmu or None)
    except (fmu_build.FmuBuildError, RailcosimError) as exc:
        raise fail(str(exc)) from exc
    for p in paths:
        remove_stale_unpacked(p)
        typer.echo(f"built {p} ({p.stat().st_size / 1024:.0f} KiB)")


@app.command()
def validate(
    fmus: list[Path] = typer.Argument(None, metavar="FMU",
                                      help="FMU files (default: build/fmus/*.fmu)"),
    scenario: Path = typer.Option(None, "--scenario", "-s", metavar="SCENARIO",
                                  help="also check the wiring of this scenario's system (its "
                                  "FMUs and connections)"),
) -> None:
    """Check FMUs with fmpy's validator and railcosim's interface promises, and the
    wiring of a system (the default one, or --scenario's) for algebraic loops."""
    paths = fmus or sorted(DEFAULT_FMU_DIR.glob("*.fmu"))
    if not paths and scenario is None:
        raise fail(f"no FMU given and none in {DEFAULT_FMU_DIR}/ (run `railcosim build`)")
    failed = 0 if fmus or scenario is not None else _check_wiring(None)
    for p in paths:
        verdict = validate_one(p)
        failed += not verdict.compliant
        typer.echo(verdict_text(verdict))
    if scenario is not None:
        failed += _check_wiring(scenario)
    if failed:
        raise typer.Exit(1)


def _check_wiring(scenario: Path | None) -> int:
    """Print the verdict on a system's wiring (the default system of build/fmus/ when
    ``scenario`` is None); 1 if it closes an algebraic loop or cannot be read, else 0."""
    from fmpy import read_model_description  # deferred: fmpy (cli/ loads for --help)

    # deferred: the master's modules (as in build), off every start-up
    from ..cosim.fmu_instance import rows_of
    from ..cosim.interface_check import connections_made, fmu_file_problems
    from ..cosim.system import default_system  # deferred: as above

    # deferred: as above
    from ..cosim.transfer_plan import algebraic_loops, describe_loop, feedthrough_of
    from ..study.runner import build_system  # deferred: scipy (via study.scenario)
    from ..study.scenario import load_scenario  # deferred: scipy (via fmus/wheelrail)

    try:
        system = (default_system(DEFAULT_FMU_DIR) if scenario is None
                  else build_system(load_scenario(scenario)))
        unreadable = fmu_file_problems({r: c.path for r, c in system.components.items()})
        if unreadable:
            raise RailcosimError("; ".join(unreadable))
        deps, rows = {}, {}
        for role, comp in system.components.items():
            md = read_model_description(str(comp.path))
            rows[role] = rows_of(md)
            deps[role] = feedthrough_of(md, rows[role])
    except (RailcosimError, OSError) as exc:
        raise fail(str(exc)) from exc
    conns = connections_made(system.connections, rows)
    where = f"system of {scenario}" if scenario is not None else "default system"
    loops = algebraic_loops(conns, deps)
    if not loops:
        typer.echo(f"{where}: {len(conns)} connections, no algebraic loop")
        return 0
    typer.echo(f"{where}: {len(loops)} algebraic loop(s) across FMU boundaries:")
    for lp in loops:
        typer.echo(f"  - {describe_loop(lp)}")
    return 1


@app.command("docs-interfaces")
def docs_interfaces(
    path: Path = typer.Option(Path("docs/interfaces.md"), metavar="FILE",
                              help="document to update"),
) -> None:
    """Regenerate the FMU variable tables in docs/interfaces.md from the code."""
    from railcosim.fmus.buildtools.interfaces_doc import update  # deferred: as in build

    if not path.is_file():
        raise fail(f"--path {path}: no such file (the document whose generated tables are "
                   "updated in place)")
    try:
        output_file(path, "--path")
    except RailcosimError as exc:
        raise fail(str(exc)) from exc
    changed = update(path)
    typer.echo(f"{path}: {'updated' if changed else 'already up to date'}")


def build_if_missing() -> None:
    """Build the FMUs into the default folder when it holds none yet (``demo`` and
    ``reproduce`` on first use of an installed railcosim: one line, then the build);
    a build failure exits 2 naming it, as ``railcosim build`` does."""
    from railcosim.fmus.buildtools import fmu_build  # deferred: as in build

    from ..study import locations  # deferred: importlib.resources, off every start-up

    where = locations.default_fmu_dir()
    if any(where.glob("*.fmu")):
        return
    typer.echo(f"no FMUs in {where}/ yet: building them first (`railcosim build`; "
               "a few minutes the first time, the compiled kernels are cached)", err=True)
    try:
        for p in fmu_build.build_all(where, None):
            typer.echo(f"built {p} ({p.stat().st_size / 1024:.0f} KiB)", err=True)
    except (fmu_build.FmuBuildError, RailcosimError) as exc:
        raise fail(str(exc)) from exc
