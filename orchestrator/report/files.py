"""Atomic writing of result files: a temporary file first, then ``os.replace``.

A failed or interrupted write never leaves a half-written file under its final
name; every file gets the mode a plain ``open`` would give (docs/orchestrator.md,
"Results").
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: Path, write: Any) -> Path:
    """Call ``write(tmp_path)`` then move the temporary file onto ``path``, with the
    mode a plain ``open`` would give (``0o666`` less the umask; ``mkstemp`` makes it
    owner-only)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
        os.close(fd)
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json(path: Path, data: Any) -> Path:
    """``data`` as indented JSON (NaN refused), synced to disk, written atomically."""
    def w(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8") as f:
            json.dump(data, f, indent=2, allow_nan=False)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
    return atomic_write(path, w)
