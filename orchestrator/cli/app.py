"""The ``railcosim`` typer application and its global options; each subcommand module
of this package registers its commands on :data:`app` (:mod:`railcosim.orchestrator.cli`
imports them all)."""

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
