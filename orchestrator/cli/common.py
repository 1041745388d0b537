"""What the subcommands share: the one-line failure, its prefix and the ``--set`` parser.

Every message railcosim prints on stderr about a failure starts with
``railcosim <command>: `` (``railcosim: `` only where no command has been chosen
yet, e.g. a Ctrl-C while the command line starts): :func:`say` and :func:`fail`
add it, so no command spells its own prefix.
"""

from __future__ import annotations

import typer

#: The subcommand being run (set by :class:`.app.RailcosimGroup` when it resolves one).
COMMAND: dict[str, str | None] = {"name": None}


def prefix() -> str:
    """``railcosim <command>`` inside a subcommand, else ``railcosim``."""
    name = COMMAND["name"]
    return f"railcosim {name}" if name else "railcosim"


def say(message: str) -> None:
    """Print ``railcosim <command>: message`` on stderr (a failure or a warning)."""
    typer.echo(f"{prefix()}: {message}", err=True)


def fail(message: str, code: int = 2) -> typer.Exit:
    """:func:`say` ``message``; the ``typer.Exit`` to raise (exit ``code``, 2: bad input)."""
    say(message)
    return typer.Exit(code)


def parse_sets(sets: list[str] | None, example: str = "") -> dict[str, str]:
    """``--set KEY=VALUE`` options as a dict; exit 2 naming a malformed one (with
    ``example``, e.g. ``"vehicle.speed='40 ft/s'"``, as a hint)."""
    out = {}
    for item in sets or []:
        if "=" not in item:
            hint = f", e.g. --set {example}" if example else ""
            raise fail(f"--set {item!r}: expected key=value{hint}")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out
