"""The ``railcosim`` console script: the command line, with Ctrl-C while it starts.

Importing the command line (typer, rich and the subcommand modules) takes about
half a second; a Ctrl-C then would otherwise show a traceback of whatever module
was being imported. Once a command runs, its own handling applies (a run stops
between steps and writes what it has, orchestrator/interrupt.py).
"""

from __future__ import annotations

import sys

from .interrupt import EXIT_INTERRUPTED


def main() -> None:
    """Console-script entry point."""
    try:
        # deferred: typer and every subcommand module, so that a Ctrl-C while they load
        # is answered with one line (module docstring)
        from .cli import app
    except KeyboardInterrupt:
        sys.stderr.write("railcosim: interrupted while starting; nothing was done\n")
        raise SystemExit(EXIT_INTERRUPTED) from None
    try:
        app()
    except KeyboardInterrupt:  # outside a command's own handling (argument parsing)
        sys.stderr.write("railcosim: interrupted; nothing was done\n")
        raise SystemExit(EXIT_INTERRUPTED) from None
