"""The ``railcosim`` command line (typer). Subcommands only parse and call library code.

:data:`app` (:mod:`.app`) with every subcommand registered: each module below adds
its commands to it when imported.
"""

from __future__ import annotations

from .app import app

__all__ = ["app", "main"]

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
