"""Generate the variable tables of docs/interfaces.md from the FMUs' variable tables.

The document is hand-written prose with one generated block per FMU between
``<!-- BEGIN GENERATED: <Identifier> -->`` and ``<!-- END GENERATED: <Identifier> -->``;
``railcosim docs-interfaces`` rewrites the blocks, and a test checks they are current.
"""

from __future__ import annotations

import re
from pathlib import Path

from railcosim.fmus.buildtools.fmu_build import available, variable_table
from railcosim.fmus.buildtools.registry import FmuSpec

_ORDER = ("parameter", "input", "output", "local")


def _start(var) -> str:
    if var.causality in ("output", "local"):
        return ""
    starts = var.start_values()
    value = starts[0] if len(set(map(str, starts))) == 1 else starts
    if isinstance(value, float):
        return f"{value:.6g}"
    return f"`{value!r}`" if isinstance(value, str) else str(value)


def block(spec: FmuSpec) -> str:
    """The markdown table of one FMU's variables."""
    lines = ["| name | causality | type | unit | start | meaning |",
             "|---|---|---|---|---|---|"]
    table = sorted(variable_table(spec), key=lambda v: _ORDER.index(v.causality))
    for var in table:
        name = f"`{var.name}[1..{var.size}]`" if var.size else f"`{var.name}`"
        unit = var.unit if var.type == "Real" else ""
        meaning = var.description.replace("|", "\\|")
        if var.depends_on:
            meaning += f" (direct feedthrough of {', '.join(var.depends_on)})"
        lines.append(f"| {name} | {var.causality} | {var.type} | {unit} | {_start(var)} "
                     f"| {meaning} |")
    return "\n".join(lines)


def render(text: str) -> str:
    """``text`` with every generated block brought up to date."""
    for spec in available():
        begin = f"<!-- BEGIN GENERATED: {spec.identifier} -->"
        end = f"<!-- END GENERATED: {spec.identifier} -->"
        pattern = re.compile(re.escape(begin) + r"\n(?:.*?\n)?" + re.escape(end), re.S)
        if not pattern.search(text):
            text += f"\n{begin}\n{end}\n"
        text = pattern.sub(lambda _m, s=spec, b=begin, e=end: f"{b}\n{block(s)}\n{e}", text)
    return text


def update(path: Path) -> bool:
    """Rewrite ``path`` in place; True if it changed."""
    old = path.read_text()
    new = render(old)
    if new != old:
        path.write_text(new)
    return new != old
