"""WheelRail preprocessing and offline checks: profiles, contact geometry, tables, plots.

Never packed into WheelRail.fmu (the build leaves every ``preprocessing/`` folder
out, ``buildtools/fmu_build.py``): scipy and matplotlib are allowed here. These
modules import the run-time table format (``geometry_table``); nothing packed
imports them. The FMU only loads tables (docs/interfaces.md, "WheelRail.fmu").
"""
