"""Compile and run the C host ``fmu_host.c`` on an FMU (tests and benchmarks/crash_counter.py).

By default the host runs as a tool that knows nothing of Python would, on the
machine that built the FMUs: an empty environment (only ``PATH``, :func:`empty_env`),
no libpython preloaded, no ``PYTHONPATH`` (docs/interfaces.md, "What a host
needs"). ``preload=True`` with :func:`host_env` is the older route a host may
still take: libpython loaded with ``RTLD_GLOBAL`` first and the environment's
site-packages on ``PYTHONPATH``.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from railcosim.fmus.runtime.native import libpython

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


def compile_host(out_dir: Path) -> Path:
    """Compile the host with ``cc`` into ``out_dir`` (not linked to Python)."""
    exe = Path(out_dir) / "fmu_host"
    subprocess.run(["cc", "-O1", "-Wall", "-Wextra", "-o", str(exe), str(SOURCE), "-ldl"],
                   check=True, capture_output=True, text=True)
    return exe


def empty_env() -> dict[str, str]:
    """What ``env -i PATH=/usr/bin:/bin`` leaves: a tool started with no environment."""
    return {"PATH": "/usr/bin:/bin"}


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


def real_outputs(folder: Path) -> list[int]:
    """Value references of the unpacked FMU's Real outputs."""
    root = ET.parse(Path(folder) / "modelDescription.xml").getroot()
    return [int(sv.get("valueReference")) for sv in root.iter("ScalarVariable")
            if sv.get("causality") == "output" and sv.find("Real") is not None]


def run_host(exe: Path, folder: Path, identifier: str, guid: str, steps: int = 100, *,
             wrapper: list[str] | None = None, env: dict[str, str] | None = None,
             timeout: float = 600.0, preload: bool = False,
             outputs: list[int] | None = None,
             others: list[tuple[Path, str, str]] = ()) -> subprocess.CompletedProcess:
    """Run the host on an unpacked FMU, by default in :func:`empty_env` without a
    preload (``wrapper``: e.g. valgrind and its options; ``outputs``: Real value
    references read after the last step, which must be finite: exit code 5;
    ``others``: ``(folder, identifier, guid)`` of FMUs instantiated first, in the
    same process, and stepped beside it)."""
    cmd = [*(wrapper or []), str(exe), str(folder), identifier, guid, str(steps)]
    for other in others:
        cmd += ["-f", str(other[0]), other[1], other[2]]
    if outputs:
        cmd += ["-o", ",".join(map(str, outputs))]
    if preload:
        cmd.append(str(libpython()))
    return subprocess.run(cmd, capture_output=True, text=True,
                          env=env if env is not None else empty_env(), timeout=timeout)


def other_python() -> tuple[Path | None, Path | None]:
    """``(python, libpython)`` of another CPython minor version installed beside this
    one (pyenv: ``<root>/versions/3.12.1/``), the nearest minor first (the newer of
    two equally near); Nones if there is none."""
    mine = f"{sys.version_info.major}.{sys.version_info.minor}"

    def distance(lib: Path) -> tuple[int, int]:
        minor = int(lib.parent.parent.name.split(".")[1])
        return abs(minor - sys.version_info.minor), -minor

    for lib in sorted(Path(sys.base_prefix).parent.glob("3.*/lib/libpython3.*.so.1.0"),
                      key=distance):
        if f"libpython{mine}." not in lib.name:
            minor = lib.name.removeprefix("libpython").split(".so")[0]
            exe = lib.parent.parent / "bin" / f"python{minor}"
            return (exe if exe.is_file() else None), lib
    return None, None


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
