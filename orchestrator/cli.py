"""The ``railcosim`` command line (typer). Subcommands only parse and call library code."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="railcosim",
    help="Dynamic curve entry of rail transit vehicles as FMI 2.0 co-simulation.",
    no_args_is_help=True,
    add_completion=False,
)

# Subcommands are defined in their own modules and registered here, one line each.
# --- subcommand registration (keep one import per line) ---
from . import cli_fmus  # noqa: E402,F401  build, validate, docs-interfaces
from . import cli_track_demo  # noqa: E402,F401  track-demo
from . import cli_run  # noqa: E402,F401  run, demo
from . import cli_sweep  # noqa: E402,F401  sweep
from . import cli_reproduce  # noqa: E402,F401  reproduce
from . import cli_contact_table  # noqa: E402,F401  contact-table
from . import cli_ssp  # noqa: E402,F401  export-ssp


def main() -> None:
    """Console-script entry point."""
    app()
