"""Where an FMU is unpacked: one persistent folder per FMU archive, shared by its instances.

fmpy unpacks an FMU into a new temporary folder per instance by default. The
railcosim master instead unpacks each FMU archive once, beside the FMU, in a
folder named after the FMU file and the SHA-256 of the archive's bytes:
``build/fmus/.WheelRail.<hash>/``, so a run does not extract every FMU again.
The key is the content, not the GUID: an FMU replaced in place by another build
with the same GUID (a vendor's update, an FMU edited by another tool, a
hand-changed resource) has other bytes and so gets a folder of its own, and
never runs the old unpacked copy. Hashing a 300 KiB FMU takes well under a
millisecond, less than the ``stat`` calls a size-and-mtime key would save.

The folder is created by unpacking into a temporary sibling and renaming it into
place, which is atomic, so concurrent processes (Dask workers) never see a
half-unpacked folder. When a new folder is made, the folders of earlier contents
of the same FMU file (and those of the former GUID-keyed layout) are removed:
their archive no longer exists, nothing can use them again. (The compiled
kernels do not depend on this folder: the FMU's Python package keeps them in a
per-user cache, ``fmus/runtime/kernel_cache.py``.)
"""

from __future__ import annotations

import hashlib
import re
import shutil
import tempfile
import zipfile
from pathlib import Path

#: marker written last into a complete unpacked folder (it holds the full hash)
_COMPLETE = ".railcosim-unpacked"
#: hex digits of the content hash in the folder name (80 bits)
_TAG_LENGTH = 20


def content_hash(fmu: Path) -> str:
    """SHA-256 of the FMU archive's bytes (hex)."""
    digest = hashlib.sha256()
    with Path(fmu).open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def unpack_folder(fmu: Path, digest: str | None = None) -> Path:
    """The persistent unpacked folder of ``fmu`` as its bytes are now (``digest``: its
    :func:`content_hash`, computed when not given)."""
    digest = digest or content_hash(fmu)
    return Path(fmu).resolve().parent / f".{Path(fmu).stem}.{digest[:_TAG_LENGTH]}"


def shared_unpack(fmu: Path) -> Path | None:
    """The persistent unpacked folder of ``fmu``, unpacking it first if needed.

    Returns None when the FMU's folder is not writable (the caller then unpacks
    into a temporary folder of its own, as fmpy does).
    """
    digest = content_hash(fmu)
    target = unpack_folder(fmu, digest)
    if (target / _COMPLETE).is_file():
        return target
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{Path(fmu).stem}.unpacking.", dir=target.parent))
    except OSError:
        return None
    try:
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(tmp)
        (tmp / _COMPLETE).write_text(digest + "\n")
        try:
            tmp.rename(target)
        except OSError:
            if not (target / _COMPLETE).is_file():  # neither ours nor a complete rival
                raise
    except OSError:
        return None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    remove_stale_unpacked(fmu, digest)
    return target


def stale_folders(fmu: Path, digest: str | None = None) -> list[Path]:
    """Unpacked folders beside ``fmu`` of other contents of that file: ``.<stem>.<tag>``
    with a tag of no dot (a content hash, or a GUID of the former layout), except the
    one of the archive as it is now and any folder still being unpacked."""
    keep = unpack_folder(fmu, digest)
    name = re.compile(rf"\.{re.escape(Path(fmu).stem)}\.[0-9A-Za-z-]+")
    return [f for f in keep.parent.iterdir()
            if f.is_dir() and f != keep and name.fullmatch(f.name)]


def remove_stale_unpacked(fmu: Path, digest: str | None = None) -> None:
    """Remove the unpacked folders of earlier contents of ``fmu`` (:func:`stale_folders`)."""
    for folder in stale_folders(fmu, digest):
        shutil.rmtree(folder, ignore_errors=True)
