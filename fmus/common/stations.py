"""The stations the FMUs serve: four wheelsets, two trucks, the carbody (model.md §0, §3).

Structural sizes, fixed at build: Track.fmu outputs its geometry at the seven
stations, WheelRail.fmu serves the four wheelsets, Vehicle.fmu has the bodies.
Every FMU, the master's interface check and the results read them from here;
each FMU's parameter table declares them with the two rows at the end.

Bundled into every FMU: standard library only.
"""

from __future__ import annotations

from .parameters import Param

N_WHEELSETS = 4  #: wheelsets, leading first (two per truck)
N_TRUCKS = 2  #: trucks, front first
N_STATIONS = N_WHEELSETS + N_TRUCKS + 1  #: wheelsets 1..4, truck 1, truck 2, carbody

_STRUCTURAL = "structural size of this build; rebuild with another size"

#: the number of wheelsets as a parameter row (only this build's value is allowed)
N_WHEELSETS_PARAM = Param(
    "n_wheelsets", type="Integer", default=N_WHEELSETS, choices=(N_WHEELSETS,),
    why=_STRUCTURAL, description=f"number of wheelsets (structural; this build: {N_WHEELSETS})")
#: the number of stations as a parameter row (only this build's value is allowed)
N_STATIONS_PARAM = Param(
    "n_stations", type="Integer", default=N_STATIONS, choices=(N_STATIONS,),
    why=_STRUCTURAL, description=f"number of stations (structural; this build: {N_STATIONS})")
