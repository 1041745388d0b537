"""Compile the railcosim FMI 2.0 runtime (``railcosim_fmi2.c``) for this platform.

The library embeds CPython and drives the FMU's pythonfmu ``Fmi2Slave`` class;
it replaces pythonfmu's prebuilt binary for the platform it is compiled on
(docs/interfaces.md, "Which binary an FMU carries"). It is compiled with the
system C compiler against this interpreter's headers (``sysconfig``) and is not
linked to libpython: the Python symbols come from the host process, which is
either Python itself or loads libpython first.

``RAILCOSIM_FMU_RUNTIME`` chooses: ``native`` (compile; a failure is an error),
``stock`` (pythonfmu's binary), unset (compile when a compiler and the Python
headers exist, else pythonfmu's binary with a note).
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

SOURCE = Path(__file__).resolve().parent / "railcosim_fmi2.c"
#: FMI 2.0 binary folders this runtime can be compiled for
_FOLDERS = {("Linux", "x86_64"): ("linux64", ".so")}


class RuntimeBuildError(RuntimeError):
    """The native runtime was asked for and could not be compiled (names why)."""


def platform_folder() -> tuple[str, str] | None:
    """``(binaries folder, library suffix)`` of this platform, or None if unsupported."""
    return _FOLDERS.get((platform.system(), platform.machine()))


def choice() -> str:
    """``native``, ``stock`` or ``auto`` from ``RAILCOSIM_FMU_RUNTIME``."""
    value = os.environ.get("RAILCOSIM_FMU_RUNTIME", "").strip().lower() or "auto"
    if value not in ("native", "stock", "auto"):
        raise RuntimeBuildError(f"RAILCOSIM_FMU_RUNTIME={value!r}; allowed: native, stock "
                                "or unset")
    return value


def compiler() -> str | None:
    """The C compiler: ``$CC``, else ``cc`` or ``gcc`` on PATH."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def compile_runtime(out_dir: Path) -> tuple[Path | None, str]:
    """Compile the runtime into ``out_dir``; returns ``(library or None, note)``.

    The note says which binary the FMUs carry and why; with ``native`` requested
    a failure raises :class:`RuntimeBuildError` instead.
    """
    wanted = choice()
    if wanted == "stock":
        return None, "pythonfmu's stock binary (RAILCOSIM_FMU_RUNTIME=stock)"
    folder = platform_folder()
    include = Path(sysconfig.get_paths()["include"])
    cc = compiler()
    reason = None
    if folder is None:
        reason = f"no railcosim runtime for {platform.system()} {platform.machine()}"
    elif cc is None:
        reason = "no C compiler (cc, gcc or $CC) on PATH"
    elif not (include / "Python.h").is_file():
        reason = f"no Python headers ({include / 'Python.h'} missing)"
    if reason is not None:
        if wanted == "native":
            raise RuntimeBuildError(f"cannot compile the railcosim FMU runtime: {reason}")
        return None, f"pythonfmu's stock binary ({reason})"
    assert folder is not None and cc is not None
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = out_dir / f"railcosim_fmi2{folder[1]}"
    # -z nodelete: a host's dlclose never unmaps code the interpreter may still reach
    cmd = [cc, "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wextra",
           f"-I{include}", f"-I{SOURCE.parent}", str(SOURCE), "-o", str(lib),
           "-Wl,-z,nodelete", "-lpthread", "-ldl"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        detail = proc.stderr.strip()[-2000:]
        if wanted == "native":
            raise RuntimeBuildError(f"compiling the railcosim FMU runtime failed "
                                    f"({' '.join(cmd)}):\n{detail}")
        return None, f"pythonfmu's stock binary (the compiler failed: {detail[:300]})"
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    return lib, f"railcosim runtime for {folder[0]} (Python {version}, {Path(cc).name})"
