"""What a path given as a scenario is, before it is read as TOML.

A scenario is a TOML file. Users also hand the commands the folder of
scenarios, an FMU (the exported ``system.fmu``) or an SSP package;
:func:`check_scenario_path` names what was given and what to do instead, so
the message points at the real mistake (not "no such scenario file" for a
folder, nor "not UTF-8 text" for an FMU).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from ..errors import ScenarioError


def check_scenario_path(path: Path) -> None:
    """Raise :class:`ScenarioError` unless ``path`` is a file that can be a scenario."""
    if path.is_dir():
        files = sorted(path.glob("*.toml"))
        hint = (f"; give one of its {len(files)} scenario files, e.g. {files[0]}" if files
                else "; it holds no scenario file (*.toml)")
        raise ScenarioError(f"{path}: is a folder, not a scenario file{hint}")
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    suffix = path.suffix.lower()
    if suffix == ".fmu":
        raise ScenarioError(f"{path}: is an FMU, not a scenario file (a TOML file; its "
                            "[fmu.<role>] path names an FMU); run an exported system FMU "
                            f"in an FMI host, e.g. `fmpy simulate {path}`")
    if suffix == ".ssp":
        raise ScenarioError(f"{path}: is an SSP package, not a scenario file; "
                            f"`railcosim run {path} --out DIR` runs it")
    if zipfile.is_zipfile(path):
        raise ScenarioError(f"{path}: is a zip archive, not a scenario file (a TOML file)")
