"""Which time-series columns hold a wheel's lateral force and contact work.

The result columns are named ``role.row[i]`` after the FMUs' variables
(:class:`~railcosim.orchestrator.cosim.observers.Recorder`); the summary
(:mod:`~railcosim.orchestrator.report.results`), the plots and the report's
figures find the leading outer wheel's force and work through these names
(docs/orchestrator.md, "Results", definitions).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

#: Per-wheel lateral force rows of the wheelrail role, first present used, with the sign
#: that makes a flanging force on the outer wheel positive: ``Y_s`` is the force of the
#: rail on the wheel, positive toward the track centre; ``F_rail_s`` the force of the
#: wheel on its rail, +y (outward for the right rail, so its sign flips there).
LATERAL_FORCE_ROWS: tuple[tuple[str, str], ...] = (("Y_{s}", "toward_centre"),
                                                  ("F_rail_{s}", "plus_y"))


def lateral_force_column(columns: Mapping[str, Any], side: str,
                         ws: int = 1) -> tuple[str | None, float]:
    """(column, sign) of the lateral force of one wheel, outward-on-rail positive."""
    for pattern, kind in LATERAL_FORCE_ROWS:
        name = f"wheelrail.{pattern.format(s=side)}[{ws}]"
        if name in columns:
            sign = 1.0 if kind == "toward_centre" else (-1.0 if side == "R" else 1.0)
            return name, sign
    return None, 1.0


def outer_side(hand: str) -> str:
    """'R' for a left-hand curve (outer rail on the -y side), 'L' for a right-hand one."""
    return "R" if hand == "left" else "L"


def work_columns(columns: Mapping[str, Any], side: str, ws: int) -> list[str] | None:
    """The columns whose sum is the contact work of one wheel (the Wheel-rail FMU's
    ``W_s``, already the sum of the wheel's patches), or None."""
    name = f"wheelrail.W_{side}[{ws}]"
    return [name] if name in columns else None
