"""Where an FMU is unpacked: one persistent folder per FMU build, shared by its instances.

fmpy unpacks an FMU into a new temporary folder per instance by default. The
railcosim master instead unpacks each FMU build once, beside the FMU, named
after the FMU and its GUID (content-derived at build time, so a rebuild with
changed sources gets a new folder): ``build/fmus/.WheelRail.<guid>/``, so a run
does not extract every FMU again. (The compiled kernels do not depend on it:
the FMU's Python package keeps them in a per-user cache,
``fmus/runtime/kernel_cache.py``.) The folder is created by unpacking into a
temporary sibling and renaming it into place, which is atomic, so concurrent
processes (Dask workers) never see a half-unpacked folder.
"""

from __future__ import annotations

import re
import shutil
import tempfile
import zipfile
from pathlib import Path

#: marker written last into a complete unpacked folder
_COMPLETE = ".railcosim-unpacked"


def unpack_folder(fmu: Path, guid: str) -> Path:
    """The name of the persistent unpacked folder of ``fmu`` with ``guid``."""
    tag = re.sub(r"[^0-9A-Za-z-]", "", guid)[:40] or "noguid"
    return fmu.resolve().parent / f".{fmu.stem}.{tag}"


def shared_unpack(fmu: Path, guid: str) -> Path | None:
    """The persistent unpacked folder of ``fmu``, unpacking it first if needed.

    Returns None when the FMU's folder is not writable (the caller then unpacks
    into a temporary folder of its own, as fmpy does).
    """
    target = unpack_folder(fmu, guid)
    if (target / _COMPLETE).is_file():
        return target
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{fmu.stem}.unpacking.", dir=target.parent))
    except OSError:
        return None
    try:
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(tmp)
        (tmp / _COMPLETE).write_text(guid + "\n")
        try:
            tmp.rename(target)
        except OSError:
            if not (target / _COMPLETE).is_file():  # neither ours nor a complete rival
                raise
    except OSError:
        return None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return target


def remove_stale_unpacked(fmu: Path, guid: str) -> None:
    """Remove the unpacked folders of earlier builds of ``fmu`` (not the one of ``guid``)."""
    keep = unpack_folder(fmu, guid)
    for folder in keep.parent.glob(f".{fmu.stem}.*"):
        if folder.is_dir() and folder != keep and ".unpacking." not in folder.name:
            shutil.rmtree(folder, ignore_errors=True)
