"""Build hook: generate the built-in contact-geometry tables into the staged package.

Called by the FMU build as ``prebuild(stage_package_dir)`` (fmus/buildtools/registry.py);
writes ``data/new_aar.csv`` and ``data/heumann.csv``. Generated, not committed.
Preprocessing only (scipy).
"""

from __future__ import annotations

from pathlib import Path

from ..geometry_table import ContactTable
from .builtin_profiles import heumann_wheel, new_aar_wheel, worn_rail
from .geometry import build_table, centred_pair

#: lateral range and step of the built-in tables [m]
Y_MAX = 0.016
STEP = 1.0e-4


def builtin_table(name: str) -> ContactTable:
    """Geometry table of a built-in pair: ``new_aar`` or ``heumann`` on the worn rail."""
    wheels = {"new_aar": new_aar_wheel, "heumann": heumann_wheel}
    if name not in wheels:
        raise ValueError(f"built-in pair {name!r}; allowed: {', '.join(wheels)}")
    setup = centred_pair(wheels[name](), worn_rail())
    return build_table(setup, y_max=Y_MAX, step=STEP)


def prebuild(stage_package_dir: Path) -> None:
    """Write the built-in tables to ``stage_package_dir/data``."""
    out = Path(stage_package_dir) / "data"
    out.mkdir(parents=True, exist_ok=True)
    for name in ("new_aar", "heumann"):
        builtin_table(name).write_csv(out / f"{name}.csv")
