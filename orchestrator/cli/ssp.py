"""``railcosim export-ssp``: a scenario's system as an SSP 1.0 package (exchange/ssp.py)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import RailcosimError
from .app import app
from .common import fail, parse_sets
from .output_check import output_file


@app.command("export-ssp")
def export_ssp_cmd(
    scenario: Path = typer.Argument(..., metavar="SCENARIO", help="scenario TOML file"),
    out: Path = typer.Option(..., "--out", "-o", metavar="FILE", help="the .ssp file to write"),
    set_: list[str] = typer.Option(None, "--set", metavar="KEY=VALUE",
                                   help="override: section.key=value"),
    validate: bool = typer.Option(True, "--validate/--no-validate",
                                  help="check against the SSP 1.0 schemas (fmpy's copies)"),
) -> None:
    """Write SystemStructure.ssd, one SSV per FMU and the FMUs into one .ssp (zip).

    `railcosim run system.ssp --out DIR` runs it with railcosim's master."""
    # deferred: fmpy (exchange.ssp), scipy (study.runner, study.scenario: via fmus/wheelrail)
    from ..exchange.ssp import export_ssp, parameter_set_name, validate_ssp
    from ..study.runner import build_system
    from ..study.scenario import load_scenario  # deferred: as above

    overrides = parse_sets(set_)
    try:
        sc = load_scenario(scenario, overrides)
        output_file(out, "--out")
        path = export_ssp(sc, build_system(sc), out, overrides=overrides)
    except RailcosimError as exc:
        raise fail(str(exc)) from exc
    typer.echo(f"wrote {path}; parameter set {parameter_set_name(sc)!r} (every component's "
               "parameters; ecos applies it only by name: docs/interfaces.md, \"Other hosts\")")
    if validate:
        problems = validate_ssp(path)
        if problems:
            raise fail("SSP 1.0 schema problems:\n  " + "\n  ".join(problems), 1)
        typer.echo(f"{path.name}: SystemStructure.ssd and every .ssv valid against the SSP 1.0 "
                   "schemas (SystemStructureDescription.xsd, SystemStructureParameterValues.xsd)")
