"""The stations the FMUs serve: four wheelsets, two trucks, the carbody (model.md §0, §3).

Structural sizes, fixed at build: Track.fmu outputs its geometry at the seven
stations, WheelRail.fmu serves the four wheelsets, Vehicle.fmu has the bodies.
Every FMU, the master's interface check and the results read them from here.

Bundled into every FMU: standard library only.
"""

from __future__ import annotations

N_WHEELSETS = 4  #: wheelsets, leading first (two per truck)
N_TRUCKS = 2  #: trucks, front first
N_STATIONS = N_WHEELSETS + N_TRUCKS + 1  #: wheelsets 1..4, truck 1, truck 2, carbody
