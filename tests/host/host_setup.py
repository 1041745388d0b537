"""What the optional host tests need: the host's package, its system libraries, and the
environment a non-Python host needs to load the FMUs.

``preload_env(fmus)``: an FMU whose library loads libpython itself (the railcosim
loader: ``self_loading``) needs nothing (the environment without ``LD_PRELOAD`` and
``PYTHONPATH``, so that nothing of the older route helps it); one that
does not needs libpython preloaded and the environment's site-packages on
``PYTHONPATH`` (docs/interfaces.md, "What a host needs"). ``RAILCOSIM_HOST_PRELOAD=1``
forces the preload, ``=0`` forbids it (to test the self-loading runtime alone).
"""

from __future__ import annotations

import ctypes
import importlib
import os
import shutil
import stat
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

#: the railcosim runtime library that the loader packed as the FMU binary loads
RUNTIME_LIBRARY = "railcosim_fmi2.so"
ECOSPY = "ecospy==0.7.2"
FMU_MANIPULATION_TOOLBOX = "fmu-manipulation-toolbox==2.0"


def ensure_package(module: str, requirement: str) -> str | None:
    """Import ``module``, installing ``requirement`` with pip into this environment if
    it is missing; the reason it cannot be had, or None."""
    try:
        importlib.import_module(module)
        return None
    except ImportError:
        pass
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", requirement],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        return f"{module} is not installed and `pip install {requirement}` failed: " \
               f"{proc.stderr.strip()[-300:]}"
    importlib.invalidate_caches()
    try:
        importlib.import_module(module)
    except ImportError as exc:
        return f"{module} does not import after `pip install {requirement}`: {exc}"
    return None


def ecos_ready() -> str | None:
    """ecospy importable with its native library loadable and its programs executable
    (ecospy 0.7.2 ships ``ecos`` and ``proxyfmu`` without the execute bit), or why not."""
    try:
        ctypes.CDLL("libtbb.so.12")
    except OSError:
        return ("ecospy 0.7.2 needs Debian's libtbb12 "
                "(apt-get update && apt-get install -y libtbb12)")
    why = ensure_package("ecospy", ECOSPY)
    if why:
        return why
    for exe in ecos_binaries().values():
        if exe.is_file():
            exe.chmod(exe.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return None


def ecos_binaries() -> dict[str, Path]:
    """ecospy's bundled ``ecos`` (command line) and ``proxyfmu`` programs."""
    import ecospy

    folder = Path(ecospy.__file__).parent / "binaries"
    return {"ecos": folder / "ecos", "proxyfmu": folder / "proxyfmu"}


def libpython() -> Path | None:
    """This interpreter's shared libpython (None for a static build)."""
    name = sysconfig.get_config_var("INSTSONAME")
    path = Path(sysconfig.get_config_var("LIBDIR") or "") / (name or "")
    return path if name and path.is_file() else None


def self_loading(fmu: Path) -> bool:
    """Whether the FMU's linux64 binary is railcosim's loader: the runtime library
    (``RUNTIME_LIBRARY``) packed beside it, and the FMU's own library needing no
    Python symbol from the process (it loads libpython itself when there is none)."""
    nm = shutil.which("nm")
    with zipfile.ZipFile(fmu) as zf, tempfile.TemporaryDirectory() as tmp:
        names = zf.namelist()
        libs = [n for n in names if n.startswith("binaries/linux64/") and n.endswith(".so")
                and not n.endswith("/" + RUNTIME_LIBRARY)]
        if nm is None or len(libs) != 1 or f"binaries/linux64/{RUNTIME_LIBRARY}" not in names:
            return False
        lib = Path(zf.extract(libs[0], tmp))
        out = subprocess.run([nm, "-D", "--undefined-only", str(lib)], capture_output=True,
                             text=True).stdout
    return not any(line.split()[-1].startswith(("Py", "_Py")) for line in out.splitlines()
                   if line.split())


def preload_env(fmus: list[Path]) -> dict[str, str]:
    """The environment for a non-Python host running ``fmus`` (module docstring)."""
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    force = env.get("RAILCOSIM_HOST_PRELOAD", "")
    if force == "0" or (force != "1" and all(self_loading(f) for f in fmus)):
        return env
    lib = libpython()
    if lib is not None:
        env["LD_PRELOAD"] = str(lib)
    env.pop("PYTHONHOME", None)
    paths = dict.fromkeys([sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]])
    env["PYTHONPATH"] = os.pathsep.join(paths)
    return env
