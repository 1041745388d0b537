"""Rail properties shared by the FMUs that declare or receive them (model.md §1.2).

Track.fmu declares each rail's lateral stiffness and damping (its parameters,
passed on as outputs); WheelRail.fmu integrates the massless rails with them
(``rails``). Both take the default and the allowed values from the
two rows here: the study's stiff rail, 1.0e7 lbf/ft, and its damping,
1.0e4 lbf*s/ft (docs/model.md §1.2).
"""

from __future__ import annotations

from .parameters import Bounds, Param
from .units import FT, LBF

#: lateral stiffness of each rail under each wheel
K_RAIL = Param("k_rail", "N/m", 1.0e7 * LBF / FT,
               "lateral stiffness of each rail under each wheel (the massless rails are "
               "integrated by the contact FMU, model.md §1.2)",
               bounds=Bounds(0.0, 1.0e12))
#: lateral damping of each rail under each wheel; a massless rail needs it (T-7)
C_RAIL = Param("c_rail", "N.s/m", 1.0e4 * LBF / FT,
               "lateral damping of each rail under each wheel", bounds=Bounds(0.0, 1.0e10),
               why="a massless rail needs damping: its velocity is (F - k y)/c, T-7")

