"""The study's two wheel profiles, by the names both FMUs give them.

Each name is a built-in contact-geometry table of WheelRail.fmu (the wheel on
the worn rail, docs/model.md §2.1) and a built-in parameter set of Vehicle.fmu
(Table 1's primary stiffness and damping differ by profile, docs/model.md §3.1).
Bundled into every FMU: standard library only.
"""

from __future__ import annotations

#: new AAR wheel (two-point tread + flange contact), Heumann wheel (single point)
PROFILES: tuple[str, ...] = ("new_aar", "heumann")
