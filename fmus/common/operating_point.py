"""The demo's operating point: the default start values the FMUs share (model.md §1.1, §3.1).

The study's main run (``scenarios/paper/conventional_new_aar.toml``): the
conventional car at 45 ft/s, its leading wheelset at the start of the entry
spiral after 100 ft of tangent. Each FMU's parameter and variable tables take
their defaults from here, so that every FMU on its own starts where the demo
starts (``fmpy simulate X.fmu`` with an input ramp shows the model at work,
docs/interfaces.md "Each FMU on its own") and the FMUs' defaults agree with
each other (tests/unit/test_parameter_contract.py).

Bundled into every FMU: standard library only.
"""

from __future__ import annotations

from .units import FT, IN, LBF

#: forward speed of the study's runs [m/s]
SPEED = 45.0 * FT
#: tangent before the entry spiral [m]; the leading wheelset starts there (the
#: study's assumption 1: the run starts with the leading wheelset at the spiral)
TANGENT_LENGTH = 100.0 * FT
#: rolling radius of a centred wheelset [m] (Table 1, model.md §3.1)
ROLLING_RADIUS = 14.0 * IN
#: static track-normal load of one wheel of the conventional car [N]: the car's
#: weight over its eight wheels, (W_c + 2 W_T + 4 W_w) / 8 with Table 1's weights
#: 70190, 4697 and 4054 lb (V-20 at rest on tangent track: 53.27 kN)
STATIC_WHEEL_LOAD = (70190.0 + 2.0 * 4697.0 + 4.0 * 4054.0) / 8.0 * LBF
