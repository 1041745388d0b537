"""Rail properties shared by the FMUs that declare or receive them (model.md §1.2).

Track.fmu declares each rail's lateral stiffness and damping (its parameters,
passed on as outputs); WheelRail.fmu integrates the massless rails with them
(``wheelrail_rails``). Both refuse the same values.
"""

from __future__ import annotations

import math


class RailParameterError(ValueError):
    """A rail stiffness or damping outside its allowed range."""


def check_rail(k: float, c: float, where: str = "") -> None:
    """Validate a rail stiffness ``k`` [N/m] and damping ``c`` [N.s/m].

    ``where`` names the element (``"[3]"``) in the message. A massless rail needs
    ``c > 0``: its velocity is ``(F - k y)/c`` (T-7).
    """
    if not (math.isfinite(k) and k > 0.0):
        raise RailParameterError(f"k_rail{where} = {k!r} N/m; allowed: finite and > 0")
    if not (math.isfinite(c) and c > 0.0):
        raise RailParameterError(
            f"c_rail{where} = {c!r} N.s/m; allowed: finite and > 0 (a massless rail needs "
            "damping)"
        )
