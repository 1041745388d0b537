"""The FMUs are drop-in (docs/interfaces.md, "What a host needs"; issue 22):

- a C host started with no environment (``env -i PATH=/usr/bin:/bin``: no preload,
  no PYTHONPATH) runs each FMU with finite outputs: 1 run per FMU
  (tests/fmu/test_runtime.py), 10 in the slow test here; three FMUs in one process;
- RAILCOSIM_LIBPYTHON and RAILCOSIM_PYTHONPATH replace what the build recorded;
  on another machine (simulated) RAILCOSIM_PYTHONPATH into a venv is enough;
- a Python of another version, in the process or named by RAILCOSIM_LIBPYTHON,
  is refused with one stderr line naming both versions, never a crash;
- a wrong GUID is refused naming both GUIDs;
- a Python host (fmpy) keeps its own interpreter: no second libpython is mapped
  even when RAILCOSIM_LIBPYTHON names another file;
- an instance's first error reaches stderr once (not again from the slave), and
  not at all with RAILCOSIM_FMU_STDERR=0.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
import c_host  # noqa: E402

HOST_DIR = Path(__file__).resolve().parents[1] / "host"
FMUS = ["Track", "TrackIrregular", "WheelRail", "Vehicle"]
MINE = sys.version.split()[0]


def _unpacked(fmu: Path, dest: Path) -> tuple[Path, str, str]:
    folder, ident, guid = c_host.unpack(fmu, dest)
    if not c_host.carries_railcosim_runtime(folder, ident):
        pytest.skip(f"{fmu.name} carries pythonfmu's stock binary (no C compiler at build)")
    return folder, ident, guid


def _finite_outputs(proc: subprocess.CompletedProcess, expected: int) -> None:
    values = [float(line.split()[2]) for line in proc.stdout.splitlines()
              if line.startswith("OUTPUT ")]
    assert len(values) == expected > 0
    assert all(math.isfinite(v) for v in values)


def _error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("FMU error: ")]


@pytest.mark.slow
@pytest.mark.parametrize("identifier", FMUS)
def test_empty_environment_ten_of_ten_runs(host_exe, fmu_path, tmp_path, identifier):
    folder, ident, guid = _unpacked(fmu_path(identifier), tmp_path / "fmu")
    outputs = c_host.real_outputs(folder)
    codes = []
    for _ in range(10):
        proc = c_host.run_host(host_exe, folder, ident, guid, 100, outputs=outputs)
        codes.append(proc.returncode)
        assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
        _finite_outputs(proc, len(outputs))
        assert not _error_lines(proc.stderr), proc.stderr
    assert codes == [0] * 10


def test_three_fmus_in_one_process_without_python(host_exe, fmu_path, tmp_path):
    """A tool with several FMUs (as ecos runs them): the first loader loads libpython,
    the others find it; a later FMU's message with '%' reaches the printf-style
    logger as itself."""
    others = [_unpacked(fmu_path(i), tmp_path / i) for i in ("Track", "WheelRail")]
    folder, ident, guid = _unpacked(fmu_path("Vehicle"), tmp_path / "Vehicle")
    outputs = c_host.real_outputs(folder)
    proc = c_host.run_host(host_exe, folder, ident, guid, 100, outputs=outputs, others=others)
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    _finite_outputs(proc, len(outputs))
    bad, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "bad")
    (bad / "resources" / "slavemodule.txt").write_text("no_such_%s_%n_module")
    proc = c_host.run_host(host_exe, bad, ident, guid, 1, others=others)
    assert proc.returncode == 3, proc.stdout[-1500:] + proc.stderr[-1500:]
    assert "cannot import the slave module 'no_such_%s_%n_module'" in proc.stdout


def test_railcosim_libpython_is_the_one_loaded(host_exe, fmu_path, tmp_path):
    """A copy of libpython elsewhere runs (with PYTHONHOME the base prefix, since
    the copy's folder holds no standard library); a missing one is named."""
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    copy = tmp_path / "libpython-copy.so"
    shutil.copyfile(c_host.libpython(), copy)
    proc = c_host.run_host(host_exe, folder, ident, guid, 10,
                           env=dict(c_host.empty_env(), RAILCOSIM_LIBPYTHON=str(copy),
                                    PYTHONHOME=sys.base_prefix))
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    missing = tmp_path / "no" / "libpython3.so"
    proc = c_host.run_host(host_exe, folder, ident, guid, 1,
                           env=dict(c_host.empty_env(), RAILCOSIM_LIBPYTHON=str(missing)))
    assert proc.returncode == 3, proc.stdout + proc.stderr
    lines = _error_lines(proc.stderr)
    assert len(lines) == 1, proc.stderr
    assert f"the libpython {missing} (RAILCOSIM_LIBPYTHON) does not load" in lines[0]


def test_railcosim_pythonpath_replaces_the_recorded_site_packages(host_exe, fmu_path,
                                                                  tmp_path):
    """A folder whose numpy fails to import, as RAILCOSIM_PYTHONPATH: it comes before
    the base interpreter's own site-packages (which may hold a numpy)."""
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    site = tmp_path / "site"
    (site / "numpy").mkdir(parents=True)
    (site / "numpy" / "__init__.py").write_text(
        "raise ModuleNotFoundError(\"No module named 'numpy'\", name='numpy')\n")
    proc = c_host.run_host(host_exe, folder, ident, guid, 1,
                           env=dict(c_host.empty_env(), RAILCOSIM_PYTHONPATH=str(site)))
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "No module named 'numpy'" in _error_lines(proc.stderr)[0]


def test_another_machine_needs_only_railcosim_pythonpath(host_exe, fmu_path, tmp_path):
    """Another machine, simulated: a virtual environment (pyvenv.cfg) whose base
    interpreter lives elsewhere. RAILCOSIM_PYTHONPATH naming its site-packages is
    the one variable: the loader takes the libpython of the venv's base."""
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    minor = f"{sys.version_info.major}.{sys.version_info.minor}"
    base, venv = tmp_path / "base", tmp_path / "venv"
    (base / "lib").mkdir(parents=True)
    (venv / "lib" / f"python{minor}").mkdir(parents=True)
    (venv / "pyvenv.cfg").write_text(f"home = {base / 'bin'}\ninclude-system-site-packages = "
                                     "false\n")
    site = venv / "lib" / f"python{minor}" / "site-packages"
    site.symlink_to(Path(sys.prefix) / "lib" / f"python{minor}" / "site-packages")
    env = dict(c_host.empty_env(), RAILCOSIM_PYTHONPATH=str(site))
    proc = c_host.run_host(host_exe, folder, ident, guid, 1, env=env)
    assert proc.returncode == 3, proc.stdout + proc.stderr  # the base has no libpython yet
    wanted = base / "lib" / f"libpython{minor}.so.1.0"
    assert f"the libpython {wanted} (the base of the virtual environment of " \
        "RAILCOSIM_PYTHONPATH) does not load" in proc.stderr
    shutil.copyfile(c_host.libpython(), wanted)  # the base interpreter: library + stdlib
    (base / "lib" / f"python{minor}").symlink_to(Path(sys.base_prefix) / "lib" / f"python{minor}")
    proc = c_host.run_host(host_exe, folder, ident, guid, 10, env=env,
                           outputs=c_host.real_outputs(folder))
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]


def test_python_of_another_version_in_the_process(fmu_path, tmp_path):
    """A Python 3.12 (another minor) host, standard library only: one stderr line."""
    python, _lib = c_host.other_python()
    if python is None:
        pytest.skip("no CPython of another minor version installed beside this one")
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    proc = subprocess.run([str(python), str(HOST_DIR / "ctypes_host.py"), str(folder), ident,
                           guid, "1"], capture_output=True, text=True, env=c_host.empty_env(),
                          timeout=300)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    lines = _error_lines(proc.stderr)
    assert len(lines) == 1, proc.stderr
    theirs = subprocess.run([str(python), "-c", "import sys; print(sys.version.split()[0])"],
                            capture_output=True, text=True).stdout.strip()
    assert lines[0].startswith(f"FMU error: Track (instance 'ctypes') in fmi2Instantiate: "
                               f"this FMU was built for Python {MINE}, but the process runs "
                               f"Python {theirs}")
    assert f"LOG 3 this FMU was built for Python {MINE}" in proc.stdout  # the logger too


def test_railcosim_libpython_of_another_version(host_exe, fmu_path, tmp_path):
    _python, lib = c_host.other_python()
    if lib is None:
        pytest.skip("no shared libpython of another minor version installed here")
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    proc = c_host.run_host(host_exe, folder, ident, guid, 1,
                           env=dict(c_host.empty_env(), RAILCOSIM_LIBPYTHON=str(lib)))
    assert proc.returncode == 3, proc.stdout + proc.stderr
    lines = _error_lines(proc.stderr)
    assert len(lines) == 1, proc.stderr
    assert f"this FMU was built for Python {MINE}, but the libpython {lib} " \
           f"(RAILCOSIM_LIBPYTHON) is Python 3." in lines[0]


def test_wrong_guid_is_refused(host_exe, fmu_path, tmp_path):
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    wrong = "{00000000-0000-0000-0000-000000000000}"
    proc = c_host.run_host(host_exe, folder, ident, wrong, 1)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    message = f"the host passed the GUID {wrong}, but this FMU's GUID is {guid}"
    assert message in proc.stdout
    lines = _error_lines(proc.stderr)
    assert len(lines) == 1 and message in lines[0], proc.stderr


def _fmpy(code: str, *args: str, env: dict[str, str] | None = None):
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, env=env, timeout=600)


def test_fmpy_keeps_its_own_python(fmu_path, tmp_path):
    """RAILCOSIM_LIBPYTHON names another file: a Python host still loads nothing."""
    copy = tmp_path / "libpython-copy.so"
    shutil.copyfile(c_host.libpython(), copy)
    env = dict(os.environ)
    env["RAILCOSIM_LIBPYTHON"] = str(copy)
    proc = subprocess.run([sys.executable, str(HOST_DIR / "fmpy_host.py"),
                           str(fmu_path("Track")), str(tmp_path / "unpack"), "5"],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    mapped = next(line for line in proc.stdout.splitlines()
                  if line.startswith("libpython mapped: "))
    assert str(copy) not in mapped
    assert mapped.count("libpython") == 2, mapped  # the label and one file


_BAD_INPUT = """
import math, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
vr = next(v.valueReference for v in md.modelVariables if v.name == "s_station[1]")
fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(sys.argv[1], sys.argv[2]),
                modelIdentifier="Track", instanceName="fmpy")
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
try:
    fmu.setReal([vr], [math.inf])
except Exception as exc:
    print("raised", exc)
fmu.freeInstance()
"""


@pytest.mark.parametrize("quiet", [False, True])
def test_first_error_reaches_stderr_once(fmu_path, tmp_path, quiet):
    """A slave's error (a non-finite input) through the runtime: one line naming
    the model, instance and FMI function; none with RAILCOSIM_FMU_STDERR=0."""
    env = {k: v for k, v in os.environ.items() if k != "RAILCOSIM_FMU_STDERR"}
    if quiet:
        env["RAILCOSIM_FMU_STDERR"] = "0"
    proc = _fmpy(_BAD_INPUT, str(fmu_path("Track")), str(tmp_path / "u"), env=env)
    assert proc.returncode == 0 and "raised" in proc.stdout, proc.stderr[-1500:]
    lines = _error_lines(proc.stderr)
    if quiet:
        assert lines == [], proc.stderr
        return
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("FMU error: Track (instance 'fmpy') in fmi2SetReal: "
                               "variable s_station[1] = inf is not finite"), lines[0]
