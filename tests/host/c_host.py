"""Compile and run the C host ``fmu_host.c`` on an FMU (tests and benchmarks/crash_counter.py).

The environment is exactly what docs/interfaces.md, "What a host needs", tells a
non-Python host to set: libpython loaded with ``RTLD_GLOBAL`` before the FMU's
library (the host's last argument), ``PYTHONHOME`` unset, and this
environment's site-packages on ``PYTHONPATH``.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "fmu_host.c"


def supported() -> str | None:
    """Why the C host cannot run here, or None."""
    if (platform.system(), platform.machine()) != ("Linux", "x86_64"):
        return f"the C host test runs on Linux x86-64 (this is {platform.system()} " \
               f"{platform.machine()})"
    if shutil.which("cc") is None:
        return "no C compiler `cc` on PATH"
    if libpython() is None:
        return "this Python has no shared libpython"
    return None


def libpython() -> Path | None:
    """The shared libpython of this interpreter (None for a static build)."""
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    libdir = sysconfig.get_config_var("LIBDIR")
    if not name or not libdir or not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    path = Path(libdir) / name
    return path if path.is_file() else None


def compile_host(out_dir: Path) -> Path:
    """Compile the host with ``cc`` into ``out_dir`` (not linked to Python)."""
    exe = Path(out_dir) / "fmu_host"
    subprocess.run(["cc", "-O1", "-Wall", "-Wextra", "-o", str(exe), str(SOURCE), "-ldl"],
                   check=True, capture_output=True, text=True)
    return exe


def host_env() -> dict[str, str]:
    """PYTHONPATH = this environment's site-packages (+ the repo's parent for the
    editable install's ``railcosim``), PYTHONHOME unset."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH")}
    paths = [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    return env


def unpack(fmu: Path, dest: Path) -> tuple[Path, str, str]:
    """Unpack ``fmu`` into ``dest``; returns ``(folder, model identifier, GUID)``."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(dest)
    return Path(dest), md.coSimulation.modelIdentifier, md.guid


def run_host(exe: Path, folder: Path, identifier: str, guid: str, steps: int = 100, *,
             wrapper: list[str] | None = None, env: dict[str, str] | None = None,
             timeout: float = 600.0) -> subprocess.CompletedProcess:
    """Run the host on an unpacked FMU (``wrapper``: e.g. valgrind and its options)."""
    cmd = [*(wrapper or []), str(exe), str(folder), identifier, guid, str(steps),
           str(libpython())]
    return subprocess.run(cmd, capture_output=True, text=True, env=env or host_env(),
                          timeout=timeout)


def carries_railcosim_runtime(folder: Path, identifier: str) -> bool:
    """The unpacked FMU's linux64 binary is the railcosim runtime (not pythonfmu's)."""
    lib = Path(folder) / "binaries" / "linux64" / f"{identifier}.so"
    return lib.is_file() and b"railcosimRuntimeInfo" in lib.read_bytes()


if __name__ == "__main__":  # python tests/host/c_host.py FMU [steps]
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        exe = compile_host(Path(tmp))
        folder, ident, guid = unpack(Path(sys.argv[1]), Path(tmp) / "fmu")
        proc = run_host(exe, folder, ident, guid, int(sys.argv[2]) if sys.argv[2:] else 100)
        print(proc.stdout[-3000:], proc.stderr[-3000:], f"exit {proc.returncode}", sep="\n")
