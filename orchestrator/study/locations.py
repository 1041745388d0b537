"""Where railcosim finds its scenarios and built FMUs, in a checkout or installed.

* the paper's scenarios: ``scenarios/paper`` of the working directory when it has
  one (a checkout, or a user's own copy to edit), else the copy installed with the
  package (``railcosim.scenarios``, package data of ``pyproject.toml``), so
  ``railcosim demo`` and ``railcosim reproduce`` run from any folder;
* the built FMUs: ``build/fmus`` of the working directory when it has one, else of
  the source tree when railcosim runs from a checkout (an editable install), else
  ``build/fmus`` of the working directory, where ``railcosim build`` writes them.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

#: the source tree this module is in when railcosim runs from a checkout
_TREE = Path(__file__).resolve().parents[2]
BUILD_FMUS = Path("build") / "fmus"
PAPER = Path("scenarios") / "paper"


def source_tree() -> Path | None:
    """The checkout railcosim runs from (editable install), or None when installed."""
    return _TREE if (_TREE / "pyproject.toml").is_file() and (_TREE / "fmus").is_dir() else None


def scenarios_dir() -> Path:
    """The installed (or the checkout's) ``scenarios`` folder."""
    return Path(str(files("railcosim.scenarios")))


def paper_dir() -> Path:
    """``scenarios/paper`` of the working directory if it has one, else the packaged one."""
    return PAPER if PAPER.is_dir() else scenarios_dir() / "paper"


def default_fmu_dir() -> Path:
    """``build/fmus`` of the working directory, else of the checkout, else the working
    directory's (where ``railcosim build`` writes by default)."""
    tree = source_tree()
    if BUILD_FMUS.is_dir() or tree is None:
        return BUILD_FMUS
    return tree / BUILD_FMUS
