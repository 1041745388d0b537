"""Build the railcosim FMUs with pythonfmu and fix their modelDescription.

Steps for each :class:`~railcosim.fmus.buildtools.registry.FmuSpec` (docs/interfaces.md,
"Building"):

1. stage ``fmus/<package>/`` (without its ``preprocessing/`` folder, which is
   never packed: :data:`NOT_PACKED`) and ``fmus/common/`` as the package
   ``railcosim_<identifier>_<digest>`` (module names unique across FMUs and
   builds, :func:`runtime_package`), run the optional prebuild hook (from the
   source tree, e.g. ``wheelrail/preprocessing/prebuild.py``) on the staged copy;
2. write the pythonfmu script ``<Identifier>.py`` (a one-class subclass of the
   slave) and let ``pythonfmu.FmuBuilder`` pack it, in a subprocess so that the
   staged modules never enter this interpreter's ``sys.modules``;
3. replace pythonfmu's modelDescription.xml by the complete one written from
   the variable table, with a GUID derived from the content, replace
   pythonfmu's binary for this platform by the railcosim loader and runtime
   compiled from ``fmus/runtime/`` (``runtime/native.py``; pythonfmu's binary
   stays where no compiler exists and for the other platforms), and repack with
   fixed timestamps and sorted entries, so two builds from the same sources
   differ only in ``generationDateAndTime``;
4. warm the per-user kernel cache of the new build (``runtime/kernel_cache.py``),
   so its first run on this machine loads compiled kernels
   (``RAILCOSIM_BUILD_WARM=0`` skips it).
"""

from __future__ import annotations

import datetime
import hashlib
import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any

from ..common.variables import expand
from ..runtime import native
from . import model_description
from .registry import FMUS, FmuSpec

FMUS_DIR = Path(__file__).resolve().parents[1]
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)
#: folders inside an FMU's source folder that the build never packs: offline code
#: (preprocessing, plots, checks; scipy and matplotlib allowed) that only the build
#: hook and the tools run. Nothing packed may import them (tests/unit/test_packing.py).
NOT_PACKED = ("preprocessing",)
_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "README.md", *NOT_PACKED)
#: copied into every runtime package as ``_kernel_cache.py``
_KERNEL_CACHE = FMUS_DIR / "runtime" / "kernel_cache.py"


class FmuBuildError(RuntimeError):
    """A build step failed; the message names the FMU and the step."""


def _version() -> str:
    try:
        # deferred: importlib.metadata (about 0.3 s cumulative under load, 6); only a build
        # reads the version, and analysis/reference_solver.py imports this module
        from importlib.metadata import version

        return version("railcosim")
    except Exception:  # pragma: no cover - running from a source tree
        return "0.0.0"


def available() -> list[FmuSpec]:
    """FMUs whose slave module exists in this source tree."""
    return [s for s in FMUS if (FMUS_DIR / s.package / f"{s.slave_module}.py").exists()]


def variable_table(spec: FmuSpec):
    """The slave's variable table, imported from the source package."""
    module = importlib.import_module(f"railcosim.fmus.{spec.package}.{spec.slave_module}")
    return getattr(module, spec.slave_class).VARIABLES


def runtime_package(spec: FmuSpec) -> str:
    """Name of the FMU's bundled package: identifier plus a digest of its sources.

    FMUs loaded into one process share ``sys.modules``: two FMUs built from the same
    folder (Track, TrackIrregular) or two builds of one FMU must never meet under
    one module name, or the second would run the first one's code. The digest covers
    the whole source folder, its unpacked ``preprocessing/`` included (that code
    writes the FMU's data).
    """
    digest = hashlib.sha256(spec.identifier.encode())
    digest.update(_KERNEL_CACHE.read_bytes())
    for root in (FMUS_DIR / "common", FMUS_DIR / spec.package):
        for f in sorted(root.rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts and f.suffix != ".pyc":
                digest.update(str(f.relative_to(FMUS_DIR)).encode())
                digest.update(f.read_bytes())
    return f"railcosim_{spec.identifier.lower()}_{digest.hexdigest()[:10]}"


def entry_script_name(spec: FmuSpec) -> str:
    """File name of the pythonfmu entry script: ``<runtime package>.py`` minus the
    ``railcosim_`` prefix, e.g. ``wheelrail_8643f53867.py``.

    pythonfmu imports the entry script by its file stem (``resources/slavemodule.txt``)
    and Python caches it by that name: with the plain identifier as stem, a second
    build of the same FMU loaded into one process would get the first build's
    module (its classes and, once its folder is removed, missing files). The model
    identifier comes from the class name and stays ``spec.identifier``.
    """
    return runtime_package(spec).removeprefix("railcosim_") + ".py"


def _stage(spec: FmuSpec, stage: Path, *, stock_binary: bool) -> Path:
    package_name = runtime_package(spec)
    pkg = stage / package_name
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(_PACKAGE_INIT.format(
        identifier=spec.identifier, package=spec.package, slave_module=spec.slave_module,
        slave_class=spec.slave_class))
    shutil.copyfile(_KERNEL_CACHE, pkg / "_kernel_cache.py")
    shutil.copytree(FMUS_DIR / "common", pkg / "common", ignore=_IGNORE)
    shutil.copytree(FMUS_DIR / spec.package, pkg / spec.package, ignore=_IGNORE)
    if spec.prebuild:
        module_name, func_name = spec.prebuild.split(":")
        module = importlib.import_module(f"railcosim.fmus.{spec.package}.{module_name}")
        getattr(module, func_name)(pkg / spec.package)
    script = stage / entry_script_name(spec)
    script.write_text(entry_script(spec, package_name, stock_binary=stock_binary))
    return pkg


def entry_script(spec: FmuSpec, runtime: str, *, stock_binary: bool | None = None) -> str:
    """The text of the pythonfmu entry script of ``spec`` importing from package ``runtime``.

    ``stock_binary``: the FMU carries pythonfmu's binary (None: as this process builds).
    """
    if stock_binary is None:
        stock_binary = _process_binary() is None
    return _SCRIPT.format(identifier=spec.identifier, runtime=runtime, package=spec.package,
                          slave_module=spec.slave_module, slave_class=spec.slave_class,
                          description=spec.description, park=_PARK if stock_binary else "")


#: ``__init__`` of the runtime package: move it to its per-user cache copy first
#: (``runtime/kernel_cache.py``), so numba's cache beside the kernels persists.
_PACKAGE_INIT = '''"""railcosim {identifier} FMU runtime package (generated by the build)."""
from . import _kernel_cache

#: the slave class (``module:class``), run by the kernel cache's warm-up
SLAVE = "{package}.{slave_module}:{slave_class}"

__path__[:] = _kernel_cache.relocate(__path__, __name__)
'''


#: The pythonfmu entry script: the slave class under the model identifier.
_SCRIPT = '''"""pythonfmu entry point of {identifier}.fmu."""
{park}
from {runtime}.{package}.{slave_module} import {slave_class}


class {identifier}({slave_class}):
    """{description}."""
'''

#: Only with pythonfmu's stock binary: its loader (``findClass`` in its C++
#: runtime) evaluates the entry script once more per instantiation with the
#: module's ``__dict__`` as globals and then releases that borrowed dict one time
#: too many; without compensation the second instance in a process finds a freed
#: module dict ("module has no attribute ...", or a crash). Each evaluation
#: therefore parks one extra reference to its globals, balancing the release.
_PARK = '''import sys as _sys

_sys.__dict__.setdefault("_railcosim_pythonfmu_globals", []).append(globals())
'''

_BUILDER = """
import sys
from pythonfmu.builder import FmuBuilder
script, dest, pkg = sys.argv[1:4]
sys.path.insert(0, str(__import__('pathlib').Path(script).parent))
FmuBuilder.build_FMU(script, dest=dest, project_files=[pkg],
                     canGetAndSetFMUstate=True, canSerializeFMUstate=True)
"""


def build_fmu(spec: FmuSpec, dest_dir: Path,
              binary: native.RuntimeBinaries | None | str = "compile") -> Path:
    """Build one FMU into ``dest_dir``; returns the FMU path.

    ``binary``: the compiled railcosim runtime packed for this platform, None for
    pythonfmu's stock binary, or ``"compile"``: the runtime this process compiled
    (:func:`runtime_binary`, once per process).
    """
    if isinstance(binary, str):
        binary = _process_binary()
    dest_dir.mkdir(parents=True, exist_ok=True)
    version = _version()
    table = variable_table(spec)
    with tempfile.TemporaryDirectory(prefix=f"railcosim_{spec.package}_") as tmp:
        tmp_path = Path(tmp)
        stage = tmp_path / "stage"
        out = tmp_path / "out"
        pkg = _stage(spec, stage, stock_binary=binary is None)
        script = stage / entry_script_name(spec)
        env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
        proc = subprocess.run(
            [sys.executable, "-c", _BUILDER, str(script), str(out), str(pkg)],
            capture_output=True, text=True, env=env, cwd=tmp,
        )
        if proc.returncode != 0:
            raise FmuBuildError(
                f"{spec.identifier}: pythonfmu build failed:\n{proc.stderr.strip()}"
            )
        raw = out / f"{spec.identifier}.fmu"
        final = dest_dir / f"{spec.identifier}.fmu"
        _repack(spec, table, raw, final, version, binary)
        if os.environ.get("RAILCOSIM_BUILD_WARM", "1").strip() != "0":
            _warm(spec, stage, env)
    return final


def _warm(spec: FmuSpec, stage: Path, env: dict[str, str]) -> None:
    """Compile the new build's kernels into the per-user cache (``runtime/kernel_cache.py``).

    A failure is a note, not a build error: the FMU then warms itself in the
    background on its first run.
    """
    package = runtime_package(spec)
    env = dict(env, PYTHONPATH=os.pathsep.join([str(stage)] + sys.path), RAILCOSIM_JIT="1")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    proc = subprocess.run([sys.executable, "-m", f"{package}._kernel_cache", "warm"],
                          capture_output=True, text=True, env=env, cwd=str(stage))
    if proc.returncode != 0:
        print(f"note: {spec.identifier}: kernel cache not warmed ({proc.stderr.strip()[-300:]}); "
              "the FMU compiles them in the background on its first run", file=sys.stderr)


_COMPILED: list[Any] = []  # [TemporaryDirectory, binaries or None]


def _process_binary() -> native.RuntimeBinaries | None:
    """The runtime compiled once per process (kept in a temporary folder)."""
    if not _COMPILED:
        tmp = tempfile.TemporaryDirectory(prefix="railcosim_runtime_")
        binary, note = runtime_binary(Path(tmp.name))
        print(f"FMU binary for this platform: {note}", file=sys.stderr)
        _COMPILED.extend([tmp, binary])
    return _COMPILED[1]


def runtime_binary(work_dir: Path) -> tuple[native.RuntimeBinaries | None, str]:
    """The railcosim runtime compiled into ``work_dir`` (None: pythonfmu's), and a note."""
    try:
        return native.compile_runtime(work_dir)
    except native.RuntimeBuildError as exc:
        raise FmuBuildError(str(exc)) from None


def _repack(spec: FmuSpec, table, raw: Path, final: Path, version: str,
            binary: native.RuntimeBinaries | None | str = "compile") -> None:
    if isinstance(binary, str):
        binary = _process_binary()
    with zipfile.ZipFile(raw) as zin:
        files = {
            info.filename: zin.read(info.filename)
            for info in zin.infolist()
            if not info.is_dir() and info.filename != "modelDescription.xml"
            and "__pycache__" not in info.filename
        }
        pythonfmu_md = zin.read("modelDescription.xml").decode()
    folder = native.platform_folder()
    if binary is not None and folder is not None:
        files.update(binary.files(folder[0], spec.identifier))
    _check_value_references(spec, table, pythonfmu_md)
    guid = model_description.content_guid(spec, table, files, version)
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = (datetime.datetime.fromtimestamp(int(epoch), datetime.UTC) if epoch
            else datetime.datetime.now(datetime.UTC))
    xml = model_description.build_xml(
        spec, table, guid=guid, generation_date=when.replace(microsecond=0).isoformat()
        .replace("+00:00", "Z"), version=version,
    )
    files["modelDescription.xml"] = xml
    tmp = final.with_suffix(".fmu.part")
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as zout:
        for name in sorted(files):
            info = zipfile.ZipInfo(name, date_time=_ZIP_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zout.writestr(info, files[name])
    tmp.replace(final)  # atomic: never a half-written FMU under the final name


def _check_value_references(spec: FmuSpec, table, pythonfmu_md: str) -> None:
    """Our value references must equal the ones the pythonfmu runtime registers."""
    root = ET.fromstring(pythonfmu_md)
    theirs = {sv.get("name"): int(sv.get("valueReference"))
              for sv in root.iter("ScalarVariable")}
    ours = {sv.fmi_name: sv.value_reference for sv in expand(table)}
    if theirs != ours:
        diff = sorted(set(theirs.items()) ^ set(ours.items()))[:5]
        raise FmuBuildError(
            f"{spec.identifier}: value references of the slave differ from its table: {diff}"
        )


def build_all(dest_dir: Path, identifiers: list[str] | None = None) -> list[Path]:
    """Build the named FMUs (default: every available one)."""
    specs = available()
    if identifiers:
        known = {s.identifier: s for s in FMUS}
        missing = [i for i in identifiers if i not in known]
        if missing:
            raise FmuBuildError(
                f"unknown FMU(s) {missing}; allowed: {', '.join(known)}"
            )
        specs = [known[i] for i in identifiers]
    return [build_fmu(s, dest_dir) for s in specs]
