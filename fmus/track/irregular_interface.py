"""Variable table of TrackIrregular.fmu: Track.fmu's table plus the irregularity rows.

Every row of Track.fmu comes first, in the same order, with the same name,
causality, type, unit and start (so value references agree too). The extra rows
follow: the parameters of the irregularity and the unstrained positions of the
rails under each wheelset, ``y_irr``/``v_irr`` (model.md §1.3, T-14, T-15), which
the contact FMU adds to its elastic rail displacements.
"""

from __future__ import annotations

from ..common.stations import N_WHEELSETS
from ..common.variables import Var
from .interface import VARIABLES as TRACK_VARIABLES

_W = N_WHEELSETS

EXTRA_VARIABLES: tuple[Var, ...] = (
    Var("irregularity_source", "parameter", type="String", start="psd",
        description="'psd': generated from the FRA track-class PSDs (model.md T-9..T-12); "
        "'csv': measured geometry from csv_file"),
    Var("track_class", "parameter", type="Integer", start=4,
        description="FRA track class 1..6 of the PSDs (6 best); source 'psd'"),
    Var("seed", "parameter", type="Integer", start=1,
        description="random seed (>= 0) of the cosine phases; source 'psd'"),
    Var("wavelength_min", "parameter", "m", 1.5,
        "shortest wavelength generated (> 0); source 'psd'"),
    Var("wavelength_max", "parameter", "m", 100.0,
        "longest wavelength generated (> wavelength_min); source 'psd'"),
    Var("n_components", "parameter", type="Integer", start=1000,
        description="number of cosines per PSD over the band (2..20000); source 'psd'"),
    Var("gauge_scale", "parameter", "1", 1.0,
        "factor on the generated gauge variation (0: alignment only); source 'psd'"),
    Var("csv_file", "parameter", type="String", start="",
        description="measured-geometry CSV (distance, alignment_left, alignment_right): "
        "absolute path or relative to the FMU resources folder; source 'csv'"),
    Var("csv_max_gap", "parameter", "m", 1.0,
        "largest distance step allowed between CSV rows (> 0); source 'csv'"),
    Var("run_in_origin", "parameter", type="String", start="spiral",
        description="where the run-in is measured from: 'spiral' (the entry spiral's "
        "start, s = tangent_length, where the paper scenarios start the leading wheelset) "
        "or 'track' (s = 0)"),
    Var("run_in_length", "parameter", "m", 0.0,
        "irregularities are zero up to run_in_length beyond the run-in origin (T-13)"),
    Var("fade_length", "parameter", "m", 10.0,
        "length over which irregularities fade in after the run-in (faired ramp, T-13)"),
    Var("irregularity_scale", "parameter", "1", 1.0,
        "factor on all irregularities (0: smooth track)"),
    Var("y_irr_L", "output", "m", description="unstrained lateral position of the left rail "
        "at each wheelset station (T-14)", size=_W, depends_on=("s_station",)),
    Var("y_irr_R", "output", "m", description="unstrained lateral position of the right rail "
        "at each wheelset station (T-14)", size=_W, depends_on=("s_station",)),
    Var("v_irr_L", "output", "m/s", description="rate of y_irr_L as the wheelsets run over "
        "it (T-15)", size=_W, depends_on=("s_station",)),
    Var("v_irr_R", "output", "m/s", description="rate of y_irr_R (T-15)",
        size=_W, depends_on=("s_station",)),
)

VARIABLES: tuple[Var, ...] = TRACK_VARIABLES + EXTRA_VARIABLES
