"""``railcosim stability``: eigenvalues and critical speed on tangent track (docs/model.md §5).

Exit codes: 0 analysis written (also when no critical speed lies in the range, or
the vehicle is unstable at every speed of it: both are stated); 2 bad input
(scenario, ``--speeds``, ``--set``, ``--vehicle-param``, curved track with
``--on-scenario-track``, FMUs not built).
"""

from __future__ import annotations

import enum
from pathlib import Path

import typer

from ..errors import RailcosimError
from .app import app
from .common import fail
from .output_check import output_dir


class Reading(enum.StrEnum):
    both = "both"
    damper_in_band = "damper_in_band"
    damper_removed = "damper_removed"


def _fail(message: str) -> typer.Exit:
    return fail(message)


def _pairs(items: list[str] | None, option: str) -> dict[str, str]:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise _fail(f"{option} {item!r}: expected name=value")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


@app.command()
def stability(
    scenario: Path = typer.Argument(..., metavar="SCENARIO",
                                    help="scenario TOML file (vehicle, profile, rails)"),
    speeds: str = typer.Option("20..250 mph", "--speeds", metavar="LOW..HIGH UNIT",
                               help="speed range"),
    n_speeds: int = typer.Option(24, "--n-speeds", metavar="N", help="grid points of the range"),
    out: Path = typer.Option(Path("results/stability"), "--out", "-o", metavar="DIR",
                             help="output folder"),
    reading: Reading = typer.Option(Reading.both, "--reading", metavar="READING",
                                    help="yaw friction damper: both | damper_in_band | "
                                    "damper_removed"),
    set_: list[str] = typer.Option(None, "--set", metavar="KEY=VALUE",
                                   help="scenario override section.key=value"),
    vehicle_param: list[str] = typer.Option(None, "--vehicle-param", metavar="NAME=VALUE",
                                            help="vehicle parameter override NAME=VALUE, a "
                                            "Table 1 key, SI without a unit (k_b2=1355.8) "
                                            "or with one (k_px=1.2e5lbf/ft); checked as "
                                            "the Vehicle FMU checks its overrides"),
    saturated: bool = typer.Option(False, "--saturated-tangent",
                                   help="linearise the saturated creep law at the centred "
                                   "state instead of linear creep"),
    on_scenario_track: bool = typer.Option(False, "--on-scenario-track",
                                           help="require the scenario's own track to be "
                                           "tangent (by default the track is tangent)"),
    plots: bool = typer.Option(True, "--plots/--no-plots", help="write PNG plots"),
    fmu_dir: Path = typer.Option(None, "--fmu-dir", metavar="DIR", help="folder of the built FMUs "
                                 "(default build/fmus; only their parameter names are read)"),
) -> None:
    """Linear stability on tangent track: eigenvalues, mode shapes, critical speed."""
    # deferred: scipy, numba (study.scenario, analysis), off every command's start-up
    # (railcosim --help)
    from ..study.scenario import load_scenario
    from ..study.stability_run import (  # deferred: as above
        DAMPER_READINGS,
        parse_speed_range,
        run_stability,
        speed_grid,
        summary_lines,
        write_outputs,
    )
    from ..study.vehicle_overrides import (  # deferred: as above
        vehicle_param_pieces,
        vehicle_problem,
        with_vehicle_overrides,
    )

    try:
        output_dir(out, "--out")  # before any work: a bad output location is one line
        lo, hi = parse_speed_range(speeds)
        grid = speed_grid(lo, hi, n_speeds)
        sets = _pairs(set_, "--set")
        sc = load_scenario(scenario, sets)
        pieces = vehicle_param_pieces(_pairs(vehicle_param, "--vehicle-param"))
        if pieces:
            sc = load_scenario(scenario, with_vehicle_overrides(sets, sc, pieces))
            problem = vehicle_problem(sc, fmu_dir)
            if problem:
                raise _fail(f"--vehicle-param {'; '.join(pieces)}: {problem}")
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc
    readings = DAMPER_READINGS if reading is Reading.both else (reading.value,)
    if sc.track.layout != "tangent" and not on_scenario_track:
        typer.echo(f"note: the scenario's {sc.track.layout} track is not used: the analysis "
                   "is about centred running on tangent track (the scenario gives the vehicle, "
                   "the profile pair and the rails)")
    try:
        run = run_stability(sc, grid, readings=readings,
                            linear_creep=not saturated, use_scenario_track=on_scenario_track,
                            fmu_dir=fmu_dir)
    except RailcosimError as exc:
        raise _fail(str(exc)) from exc
    try:
        write_outputs(run, out, plots=plots)
    except OSError as exc:
        raise _fail(f"--out {out}: cannot write the results: {exc}") from exc
    for line in summary_lines(run):
        typer.echo(line)
    typer.echo(f"results in {out}/ (stability.json, eigenvalues.csv"
               + (", root_locus.png, growth_rate.png)" if plots else ")"))
