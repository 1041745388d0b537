"""The ``railcosim`` command line (typer). Subcommands only parse and call library code."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="railcosim",
    help="Dynamic curve entry of rail transit vehicles as FMI 2.0 co-simulation.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,  # plain help: flags without type placeholders
)


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:
            typer.echo(f"railcosim {version('railcosim')}")
        except PackageNotFoundError:
            typer.echo("railcosim (not installed: no version metadata)")
        raise typer.Exit()


@app.callback()
def _options(
    show_version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                      help="print the version and exit"),
) -> None:
    """Dynamic curve entry of rail transit vehicles as FMI 2.0 co-simulation."""

# Subcommands are defined in their own modules and registered here, one line each.
# --- subcommand registration (keep one import per line) ---
from . import fmus  # noqa: E402,F401  build, validate, docs-interfaces
from . import track_demo  # noqa: E402,F401  track-demo
from . import run  # noqa: E402,F401  run, demo
from . import sweep  # noqa: E402,F401  sweep
from . import reproduce  # noqa: E402,F401  reproduce
from . import contact_table  # noqa: E402,F401  contact-table
from . import ssp  # noqa: E402,F401  export-ssp
from . import export_fmu  # noqa: E402,F401  export-fmu
from . import stability  # noqa: E402,F401  stability


def main() -> None:
    """Console-script entry point."""
    app()
