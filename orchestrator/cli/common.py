"""What the subcommands share: the one-line failure and the ``--set`` parser."""

from __future__ import annotations

import typer


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print ``railcosim: message`` on stderr; the ``typer.Exit`` to raise (exit ``code``)."""
    typer.echo(f"railcosim: {message}", err=True)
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
