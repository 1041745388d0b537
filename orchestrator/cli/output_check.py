"""Can a command write where it was told to? Checked before any work is done.

Every subcommand that writes files calls :func:`output_dir` (a folder it fills)
or :func:`output_file` (one file) on each output option first: missing parent
folders are created, then a probe file is created and removed in the folder the
outputs go to. A location that cannot be written raises :class:`OutputError`
naming the option, the path and the operating system's reason, so the command
exits with one line before minutes of simulation are spent (and never with a
traceback).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import RailcosimError


class OutputError(RailcosimError):
    """An output location cannot be created or written (option, path, reason)."""


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _probe(folder: Path, option: str, shown: Path) -> None:
    try:
        fd, probe = tempfile.mkstemp(prefix=".railcosim-write-check.", dir=folder)
    except OSError as exc:
        raise OutputError(f"{option} {shown}: cannot write in {folder}: {_reason(exc)}") from exc
    os.close(fd)
    os.unlink(probe)


def _make_dir(folder: Path, option: str, shown: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{option} {shown}: {folder} exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{option} {shown}: cannot create the folder {folder}: "
                          f"{_reason(exc)}") from exc


def output_dir(path: Path | str, option: str = "--out") -> Path:
    """Create folder ``path`` (and its parents) if needed and check it can be written."""
    folder = Path(path)
    _make_dir(folder, option, folder)
    _probe(folder, option, folder)
    return folder


def output_file(path: Path | str, option: str = "--out") -> Path:
    """Create the parent folders of file ``path`` if needed and check the file can be
    written there (an existing folder of that name is refused)."""
    file = Path(path)
    if file.is_dir():
        raise OutputError(f"{option} {file}: is a folder; give a file name")
    parent = file.parent if str(file.parent) else Path(".")
    _make_dir(parent, option, file)
    _probe(parent, option, file)
    if file.exists() and not os.access(file, os.W_OK):
        raise OutputError(f"{option} {file}: the file exists and is not writable")
    return file
