"""Compile the railcosim FMI 2.0 runtime (``railcosim_fmi2.c``) for this platform.

The library embeds CPython and drives the FMU's pythonfmu ``Fmi2Slave`` class;
it replaces pythonfmu's prebuilt binary for the platform it is compiled on
(docs/interfaces.md, "What a host needs"). Two libraries are compiled with the
system C compiler against this interpreter's headers (``sysconfig``):

- the **loader** (``railcosim_loader.c``), packed as the FMU's
  ``<modelIdentifier>.so``: no Python symbols, so any process loads it; it loads
  the libpython recorded here when the process has none, then the runtime;
- the **runtime** (``railcosim_fmi2.c``), packed beside it as
  :data:`RUNTIME_FILE`; not linked to libpython (the Python symbols come from the
  process: a Python host's own, or the one the loader loaded).

Recorded at build (compiled in): this interpreter's libpython and version, and
its environment's site-packages (the runtime puts them on ``sys.path`` of an
interpreter it starts).

``RAILCOSIM_FMU_RUNTIME`` chooses: ``native`` (compile; a failure is an error),
``stock`` (pythonfmu's binary), unset (compile when a compiler and the Python
headers exist, else pythonfmu's binary with a note).
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
import sys
import sysconfig
from dataclasses import dataclass
from pathlib import Path

SOURCE = Path(__file__).resolve().parent / "railcosim_fmi2.c"
LOADER_SOURCE = SOURCE.parent / "railcosim_loader.c"
#: C sources of the runtime and of the loader (fmu_report.c is in both: no Python)
_RUNTIME_SOURCES = (SOURCE, SOURCE.parent / "site_paths.c", SOURCE.parent / "fmu_report.c")
_LOADER_SOURCES = (LOADER_SOURCE, SOURCE.parent / "fmu_report.c")
#: the runtime's file name inside ``binaries/<platform>/`` (railcosim_loader.c loads it)
RUNTIME_FILE = "railcosim_fmi2"
#: FMI 2.0 binary folders this runtime can be compiled for
_FOLDERS = {("Linux", "x86_64"): ("linux64", ".so")}


class RuntimeBuildError(RuntimeError):
    """The native runtime was asked for and could not be compiled (names why)."""


@dataclass(frozen=True)
class RuntimeBinaries:
    """The compiled loader and runtime of one build."""

    loader: Path
    runtime: Path
    suffix: str

    def files(self, folder: str, identifier: str) -> dict[str, bytes]:
        """Archive entries: ``binaries/<folder>/<identifier>.so`` (the loader) and the
        runtime beside it."""
        return {f"binaries/{folder}/{identifier}{self.suffix}": self.loader.read_bytes(),
                f"binaries/{folder}/{RUNTIME_FILE}{self.suffix}": self.runtime.read_bytes()}


def libpython() -> Path | None:
    """The shared libpython of this interpreter (None for a static build)."""
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    libdir = sysconfig.get_config_var("LIBDIR")
    if not name or not libdir or not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    path = Path(libdir) / name
    return path if path.is_file() else None


def site_packages() -> list[str]:
    """This environment's site-packages (purelib, platlib), recorded into the runtime."""
    paths = sysconfig.get_paths()
    return list(dict.fromkeys([paths["purelib"], paths["platlib"]]))


def _recorded_defines() -> tuple[list[str], list[str]]:
    """``-D`` flags of the loader (libpython, version) and of the runtime (site-packages)."""
    def c_string(text: str) -> str:
        return json.dumps(text)  # a valid C string literal for any path

    lib = libpython()
    info = sys.version_info
    loader = [f"-DBUILD_LIBPYTHON={c_string(str(lib) if lib else '')}",
              f"-DBUILD_PY_VERSION={c_string(sys.version.split()[0])}",
              f"-DBUILD_PY_MINOR={c_string(f'{info.major}.{info.minor}')}"]
    runtime = [f"-DBUILD_SITE_PACKAGES={c_string(os.pathsep.join(site_packages()))}"]
    return loader, runtime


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


def compile_runtime(out_dir: Path) -> tuple[RuntimeBinaries | None, str]:
    """Compile loader and runtime into ``out_dir``; returns ``(binaries or None, note)``.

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
    loader_defs, runtime_defs = _recorded_defines()
    built = []
    for stem, sources, defs in ((RUNTIME_FILE, _RUNTIME_SOURCES, runtime_defs),
                                ("railcosim_loader", _LOADER_SOURCES, loader_defs)):
        lib = out_dir / f"{stem}{folder[1]}"
        # -z nodelete: a host's dlclose never unmaps code the interpreter may still reach
        cmd = [cc, "-shared", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wextra",
               f"-I{include}", f"-I{SOURCE.parent}", *defs, *map(str, sources), "-o",
               str(lib), "-Wl,-z,nodelete", "-lpthread", "-ldl"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            detail = proc.stderr.strip()[-2000:]
            if wanted == "native":
                raise RuntimeBuildError(f"compiling the railcosim FMU runtime failed "
                                        f"({' '.join(cmd)}):\n{detail}")
            return None, f"pythonfmu's stock binary (the compiler failed: {detail[:300]})"
        built.append(lib)
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    recorded = libpython() or "no shared libpython: set RAILCOSIM_LIBPYTHON"
    return (RuntimeBinaries(loader=built[1], runtime=built[0], suffix=folder[1]),
            f"railcosim runtime for {folder[0]} (Python {version}, {Path(cc).name}; "
            f"libpython {recorded})")
