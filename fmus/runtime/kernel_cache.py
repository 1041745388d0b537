"""Per-user home of an FMU's Python package, so numba's kernel cache survives new unpack folders.

numba caches a compiled function beside its source file and keys the cache by
the file's path and modification time; a host that unpacks the FMU into a new
folder per run (fmpy, most hosts) would recompile every time. The build copies
this module into each FMU's runtime package (``railcosim_<fmu>_<digest>``, the
digest covering every source); the package's ``__init__`` calls
:func:`relocate` first, which copies the package once into
``<cache root>/<package>/`` (atomically: a temporary sibling renamed into
place) and points the package's ``__path__`` there, so the kernel modules, and
numba's cache beside them, live at one stable place per user and build.

Cache root: ``$RAILCOSIM_CACHE_DIR``, else ``$XDG_CACHE_HOME/railcosim``, else
``~/.cache/railcosim``. Without a writable one the package stays where the host
unpacked it and the FMUs run on the numpy path (``common/jit.py``), noted once.

Compiling costs seconds (docs/interfaces.md, "Cold start"), more than a short
run saves, so a run never waits for it: with the kernels not yet compiled for
this build, :func:`kernels_ready` starts one background process (``python -m
<package>._kernel_cache warm``) that runs the slave for a few steps with the
kernels on, which fills numba's cache, and then writes the marker
:data:`READY`; until then every instance uses the numpy path. ``railcosim
build`` runs the same warm-up, so the FMUs it builds start warm on that machine.
"""

from __future__ import annotations

import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: written last into a complete copy of the package
COMPLETE = ".railcosim-complete"
#: written by the warm-up once every kernel the slave uses is in numba's cache
READY = ".kernels-ready"
_LOCK = ".warming.lock"
_LOCK_STALE_S = 900.0

#: the package's folder in the user cache (None: no usable cache)
HOME: Path | None = None
#: ``(text, is_warning)``: why there is no usable cache, or that a warm-up was started
_note: list[tuple[str, bool]] = []
_warm_started = [False]
_child: list[subprocess.Popen] = []


def cache_root() -> Path:
    """The per-user cache root (not created)."""
    explicit = os.environ.get("RAILCOSIM_CACHE_DIR", "").strip()
    if explicit:
        return Path(explicit)
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    if xdg:
        return Path(xdg) / "railcosim"
    return Path.home() / ".cache" / "railcosim"


def relocate(path: list[str], package: str) -> list[str]:
    """The ``__path__`` for ``package``: its per-user copy, made once, or ``path`` unchanged."""
    global HOME
    here = Path(path[0]).resolve()
    try:
        root = cache_root()
        target = root / package
        if here == target.resolve() or (target / COMPLETE).is_file():
            if not os.access(target, os.W_OK):  # numba could neither write nor use it
                raise PermissionError(f"{target} is not writable")
            HOME = target
            return [str(target)]
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{package}.copying.", dir=root))
        try:
            shutil.copytree(here, tmp / package, ignore=shutil.ignore_patterns("__pycache__"))
            (tmp / package / COMPLETE).write_text(package + "\n")
            try:
                (tmp / package).rename(target)
            except OSError:
                if not (target / COMPLETE).is_file():  # neither ours nor a complete rival's
                    raise
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    except (OSError, RuntimeError) as exc:  # RuntimeError: Path.home() without a home
        _note.append((f"no writable per-user cache for compiled kernels ({exc}); the numpy "
                      "path is used (set RAILCOSIM_CACHE_DIR to a writable folder to cache "
                      "them)", True))
        return path
    HOME = target
    return [str(target)]


def kernels_ready() -> bool:
    """The kernels load from numba's cache (marker present); if not, start the warm-up once."""
    if HOME is None:
        return False
    if (HOME / READY).is_file():
        return True
    if not _warm_started[0]:
        _warm_started[0] = True
        how = (f"while a background process compiles them into {HOME}" if _start_warm()
               else "and no Python executable was found to compile them in the background")
        _note.append(("compiled kernels of this FMU build are not cached yet; this run uses "
                      f"the numpy path, {how} (later runs load them)", False))
    return False


def take_note() -> tuple[str, bool] | None:
    """The pending one-time note ``(text, is_warning)`` (no cache, or a warm-up started)."""
    return _note.pop(0) if _note else None


def _python() -> str | None:
    """A Python executable of this interpreter's version (a C host's sys.executable is the host)."""
    exe = Path(sys.executable or "")
    if exe.name.startswith("python") and exe.is_file():
        return str(exe)
    v = f"{sys.version_info.major}.{sys.version_info.minor}"
    for prefix in (sys.exec_prefix, sys.base_exec_prefix):
        cand = Path(prefix) / "bin" / f"python{v}"
        if cand.is_file():
            return str(cand)
    return None


def warm_command(package: str) -> tuple[list[str], dict[str, str]] | None:
    """The command and environment that compile ``package``'s kernels into its cache copy."""
    python = _python()
    if python is None or HOME is None:
        return None
    paths = [str(HOME.parent)] + [p for p in sys.path if p]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(paths), RAILCOSIM_JIT="1",
               RAILCOSIM_CACHE_DIR=str(HOME.parent), RAILCOSIM_WARM_BACKGROUND="1")
    env.pop("PYTHONHOME", None)
    return [python, "-m", f"{package}._kernel_cache", "warm"], env


def _start_warm() -> bool:
    assert HOME is not None
    package = HOME.name
    spec = warm_command(package)
    if spec is None:
        return False
    cmd, env = spec
    try:
        log = open(HOME / "warm.log", "ab")  # noqa: SIM115 - handed to the child
    except OSError:
        return False
    try:
        child = subprocess.Popen(cmd, env=env, cwd=str(HOME), stdin=subprocess.DEVNULL,
                                 stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    except OSError:
        return False
    finally:
        log.close()
    _child.append(child)
    return True


def _child_of_a_run() -> bool:
    """This warm-up was started in the background by a run (not by ``railcosim build``)."""
    return os.environ.get("RAILCOSIM_WARM_BACKGROUND") == "1"


def warm(package: str) -> int:
    """Compile the kernels of ``package`` (imported from its cache copy) by running its slave.

    Runs the slave named by the package's ``SLAVE`` for a few steps with its
    defaults and the kernels on (``RAILCOSIM_JIT=1``), reading every Real output,
    which compiles and caches each kernel the slave uses; then writes
    :data:`READY`. One warm-up per package at a time (a lock file). Returns the
    exit code.
    """
    pkg = importlib.import_module(package)
    state = importlib.import_module(f"{package}._kernel_cache")  # __main__ is a second copy
    home = state.HOME
    if home is None:
        print((state.take_note() or ("no per-user cache",))[0], file=sys.stderr)
        return 1
    if (home / READY).is_file():
        return 0
    lock = home / _LOCK
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        try:
            if time.time() - lock.stat().st_mtime < _LOCK_STALE_S:
                return 0  # another warm-up is running
            lock.unlink()
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except OSError:
            return 0
    try:
        os.write(fd, f"{os.getpid()}\n".encode())
        os.close(fd)
        if _child_of_a_run():
            os.nice(10)  # yield the CPU to the run that started this warm-up
        t0 = time.perf_counter()
        module_name, class_name = pkg.SLAVE.split(":")
        cls = getattr(importlib.import_module(f"{package}.{module_name}"), class_name)
        slave = cls(instance_name="kernel-warm-up", resources=str(home.parent))
        slave.setup_experiment(0.0, None, None)
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        reals = [vr for vr, var in slave.vars.items()
                 if type(var).__name__ == "Real" and var.causality.name == "output"]
        for k in range(3):
            slave.do_step(k * 1e-3, 1e-3)
            slave.get_real(reals)
        errors = [m.msg for m in slave.log_queue if int(m.status) >= 3]
        if errors:
            print(f"warm-up of {package} logged errors: {errors[:3]}", file=sys.stderr)
            return 1
        ready = home / READY
        tmp = ready.with_suffix(".part")
        tmp.write_text(f"compiled in {time.perf_counter() - t0:.2f} s\n")
        tmp.replace(ready)
        print(f"{package}: kernels compiled and cached in {time.perf_counter() - t0:.2f} s")
        return 0
    finally:
        try:
            lock.unlink()
        except OSError:
            pass


if __name__ == "__main__":  # python -m <package>._kernel_cache warm
    if sys.argv[1:] != ["warm"]:
        print("usage: python -m <package>._kernel_cache warm", file=sys.stderr)
        raise SystemExit(2)
    raise SystemExit(warm(__spec__.parent))
