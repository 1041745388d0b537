"""The ``railcosim`` typer application and its global options; each subcommand module
of this package registers its commands on :data:`app` (:mod:`railcosim.orchestrator.cli`
imports them all).

Conventions every subcommand keeps (tested in tests/unit/test_cli_conventions.py):
``-h`` and ``--help``; every placeholder in the help is an explicit upper-case
metavar (``DIR``, ``FILE``, ``KEY=VALUE``, ...); a failure is one line starting
``railcosim <command>: `` (:mod:`.common`); Ctrl-C exits 130 with a line saying so
(commands that stop between steps say what they wrote; the others get
:class:`RailcosimGroup`'s line).
"""

from __future__ import annotations

import typer
from typer.core import TyperGroup

from ..interrupt import EXIT_INTERRUPTED
from .common import COMMAND, fail


class RailcosimGroup(TyperGroup):
    """The command group: a Ctrl-C that a subcommand does not handle itself ends it with
    exit 130 and one line (typer alone exits 130 silently)."""

    def resolve_command(self, ctx, args):  # noqa: ANN001, ANN201 - click's signature
        name, cmd, rest = super().resolve_command(ctx, args)
        COMMAND["name"] = cmd.name if cmd is not None else None  # the prefix of messages
        return name, cmd, rest

    def invoke(self, ctx):  # noqa: ANN001, ANN201 - click's signature
        COMMAND["name"] = None
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            raise fail("interrupted (Ctrl-C) before it finished; outputs it had not written "
                       "yet are missing", EXIT_INTERRUPTED) from None


app = typer.Typer(
    name="railcosim",
    cls=RailcosimGroup,
    help="Dynamic curve entry of rail transit vehicles as FMI 2.0 co-simulation.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,  # plain help: flags without type placeholders
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        # deferred: importlib.metadata (only --version reads it; it would add to every start-up)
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
