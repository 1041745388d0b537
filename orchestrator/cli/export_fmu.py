"""``railcosim export-fmu``: a scenario's whole system as one FMU (container_export.py)."""

from __future__ import annotations

from pathlib import Path

import typer

from railcosim.fmus.buildtools.fmu_validate import validate as validate_fmu
from railcosim.fmus.buildtools.fmu_validate import verdict_text

from ..errors import RailcosimError
from .app import app
from .common import fail, parse_sets
from .output_check import output_file


@app.command("export-fmu")
def export_fmu_cmd(
    scenario: Path = typer.Argument(..., metavar="SCENARIO", help="scenario TOML file"),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help="the .fmu file to write"),
    set_: list[str] = typer.Option(None, "--set", metavar="KEY=VALUE",
                                   help="override: section.key=value"),
    validate: bool = typer.Option(True, "--validate/--no-validate",
                                  help="check the written FMU as `railcosim validate` does"),
) -> None:
    """Pack the scenario's three FMUs and their connections into one FMI 2.0
    co-simulation FMU (fmpy's container, fixed step 0.5 ms).

    Run it with `fmpy simulate system.fmu`; its parameters are the scenario's
    values under `<role>.<name>`, its outputs every FMU output as `<role>.<name>`."""
    # deferred: scipy (container_export and study.scenario import it via fmus/wheelrail)
    from ..exchange.container_export import STEP_S, export_container, exposed_names
    from ..study.scenario import load_scenario

    overrides = parse_sets(set_)
    try:
        sc = load_scenario(scenario, overrides)
        output_file(out, "--out")
        path = export_container(sc, out)
    except RailcosimError as exc:
        raise fail(str(exc)) from exc
    params, outputs = exposed_names(path, "parameter"), exposed_names(path, "output")
    typer.echo(f"wrote {path}: {len(params)} parameters, {len(outputs)} outputs; "
               f"fixed step {STEP_S:g} s, stop time {sc.t_end_s:g} s")
    if validate:  # the check `railcosim validate` applies to it
        verdict = validate_fmu(path)
        if not verdict.compliant:
            raise fail(verdict_text(verdict), 1)
        typer.echo(verdict_text(verdict))
        typer.echo(f"run it with `fmpy simulate {path}`")
