"""The railcosim FMU runtime (fmus/runtime/) in hosts other than our master.

- a C program without Python of its own (tests/host/fmu_host.c) loads each FMU's
  binary in an empty environment (no preload, no PYTHONPATH), instantiates,
  steps 100 times, reads finite outputs, frees and exits 0 (more hosts and the
  10-run count: tests/fmu/test_drop_in.py);
- a malformed archive, a missing slave module, a venv as PYTHONHOME and a Python
  exception anywhere in a slave (instantiation, a setter, a step) reach the
  host's FMI logger with their message (and the value), never a crash;
- numba's cache survives a new unpack folder (the per-user kernel cache), and a
  host without a writable home runs on the numpy path, noted once.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
import c_host  # noqa: E402
from logged_fmu import LoggedFmu  # noqa: E402

from railcosim.fmus.buildtools import fmu_build  # noqa: E402

HOST_DIR = Path(__file__).resolve().parents[1] / "host"
FMUS = ["Track", "TrackIrregular", "WheelRail", "Vehicle"]


def _unpacked(fmu: Path, dest: Path, *, native: bool = True) -> tuple[Path, str, str]:
    folder, ident, guid = c_host.unpack(fmu, dest)
    if native and not c_host.carries_railcosim_runtime(folder, ident):
        pytest.skip(f"{fmu.name} carries pythonfmu's stock binary (no C compiler at build)")
    return folder, ident, guid


@pytest.mark.parametrize("identifier", FMUS)
def test_c_host_runs_each_fmu(host_exe, fmu_path, tmp_path, identifier):
    """``env -i PATH=/usr/bin:/bin``: the loader finds the recorded libpython and
    site-packages itself."""
    folder, ident, guid = _unpacked(fmu_path(identifier), tmp_path / "fmu")
    outputs = c_host.real_outputs(folder)
    proc = c_host.run_host(host_exe, folder, ident, guid, 100, outputs=outputs)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "100 steps done" in proc.stdout
    assert proc.stdout.count("OUTPUT ") == len(outputs) > 0
    assert "LOG 3" not in proc.stdout and "LOG 4" not in proc.stdout, proc.stdout[-2000:]


def test_c_host_preloading_libpython_still_runs(host_exe, fmu_path, tmp_path):
    """The older route (libpython preloaded, PYTHONPATH set): the loader uses the
    preloaded interpreter."""
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    proc = c_host.run_host(host_exe, folder, ident, guid, 100, env=c_host.host_env(),
                           preload=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]


def _script(host_exe, folder: Path, ident: str, guid: str, script: str, path: str) -> list[str]:
    """The C host's CALL lines and error LOG lines for ``script`` on one data path."""
    env = dict(c_host.host_env(), FMU_HOST_SCRIPT=script, RAILCOSIM_FMU_DATA_PATH=path,
               RAILCOSIM_FMU_STDERR="0")
    proc = c_host.run_host(host_exe, folder, ident, guid, 0, env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return [ln for ln in proc.stdout.splitlines()
            if ln.startswith(("CALL ", "LOG 3", "LOG 4"))]


def test_c_host_gets_the_same_values_states_and_refusals_on_both_paths(host_exe, fmu_path,
                                                                       tmp_path):
    """The memory data path (default) and the Python one (RAILCOSIM_FMU_DATA_PATH=python)
    in a host without Python: re-stepping from a saved (and from a serialised) state
    repeats the values, and each refusal gives the same status and message."""
    from fmpy import read_model_description

    fmu = fmu_path("Vehicle")
    folder, ident, guid = _unpacked(fmu, tmp_path / "fmu")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    param = next(v for v in md.modelVariables if v.causality == "parameter" and v.type == "Real")
    s1, fy = vr["s_station[1]"], vr["Fy_ws[2]"]
    script = (f"sr:{fy}=1000 step gr:{s1} save step gr:{s1} step gr:{s1} restore step gr:{s1} "
              f"step gr:{s1} ser restore step gr:{s1} "
              f"sr:{s1}=1 sr:{fy}=nan sr:{param.valueReference}=1 sr:100000=1 gr:100000 "
              f"gi:{fy} si:{fy}=3")
    runs = {path: _script(host_exe, folder, ident, guid, script, path)
            for path in ("memory", "python")}
    assert runs["memory"] == runs["python"]
    calls = [ln for ln in runs["memory"] if ln.startswith("CALL ")]
    values = [ln.split("value=")[1] for ln in calls if ln.startswith(f"CALL gr:{s1} ")]
    # after the save: v1, v2; restored: v3, v4; restored from the serialised state: v5
    assert values[3] == values[1] and values[4] == values[2] and values[5] == values[1]
    assert values[1] != values[2]  # the state moves: the repeat is not trivial
    assert all(" status=0" in ln for ln in calls[:17]), calls[:17]
    refused = calls[17:]
    assert [ln.split("status=")[1][:1] for ln in refused] == ["3"] * 7, refused
    text = "\n".join(runs["memory"])
    for expected in ("variable s_station[1] is an output; it cannot be set",
                     "variable Fy_ws[2] = nan is not finite; allowed: a finite value in N",
                     f"variable {param.name} is a parameter (variability fixed)",
                     "value reference out of range in [100000]",
                     f"value reference {fy} (Fy_ws[2]) is not of type Integer"):
        assert expected in text, expected


def _malformed(fmu: Path, dest: Path, drop: str) -> Path:
    """A copy of ``fmu`` without the entries under ``drop``."""
    out = dest / f"no_{drop.strip('/').replace('/', '_')}_{fmu.name}"
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            if not info.filename.startswith(drop):
                zout.writestr(info, zin.read(info.filename))
    return out


def test_archive_without_resources_is_a_logged_error(host_exe, fmu_path, tmp_path):
    bad = _malformed(fmu_path("Track"), tmp_path, "resources/")
    folder, ident, guid = _unpacked(bad, tmp_path / "fmu")
    proc = c_host.run_host(host_exe, folder, ident, guid, 1)
    assert proc.returncode == 3, proc.stdout + proc.stderr  # NULL from fmi2Instantiate
    assert "resources" in proc.stdout and "does not exist" in proc.stdout
    assert "incomplete" in proc.stdout
    # and one line on stderr naming the FMU, the function and the cause
    assert proc.stderr.count("FMU error: ") == 1, proc.stderr
    assert "FMU error: Track (instance 'host') in fmi2Instantiate: resources folder " \
        in proc.stderr


def test_archive_without_resources_in_the_master(fmu_path, tmp_path):
    from railcosim.orchestrator.cosim.fmu_instance import FmuInstance
    from railcosim.orchestrator.errors import CoSimulationError

    bad = _malformed(fmu_path("Track"), tmp_path, "resources/")
    with pytest.raises(CoSimulationError, match=r"incomplete: no resources/slavemodule.txt"):
        FmuInstance(bad, "track")


def test_missing_slave_module_is_a_logged_error(host_exe, fmu_path, tmp_path):
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    # a '%' in a message reaches a C host's printf-style logger as itself
    (folder / "resources" / "slavemodule.txt").write_text("no_such_module_100%s_here")
    proc = c_host.run_host(host_exe, folder, ident, guid, 1)
    assert proc.returncode == 3
    assert "cannot import the slave module 'no_such_module_100%s_here'" in proc.stdout
    assert "ModuleNotFoundError" in proc.stdout and "RAILCOSIM_PYTHONPATH" in proc.stdout
    assert "in fmi2Instantiate: loading the slave raised cannot import" in proc.stderr


def test_missing_numpy_is_a_logged_error(host_exe, fmu_path, tmp_path):
    """numpy not importable (shadowed by a package that fails as a missing one would;
    the base interpreter here may have its own numpy)."""
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    shadow = tmp_path / "shadow" / "numpy"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text(
        "raise ModuleNotFoundError(\"No module named 'numpy'\", name='numpy')\n")
    env = dict(c_host.empty_env(), PYTHONPATH=str(shadow.parent))  # ahead of the recorded
    proc = c_host.run_host(host_exe, folder, ident, guid, 1, env=env)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "No module named 'numpy'" in proc.stdout
    assert proc.stderr.count("FMU error: ") == 1, proc.stderr
    assert "No module named 'numpy'" in proc.stderr


def test_libpython_of_another_version_is_a_logged_error(host_exe, fmu_path, tmp_path):
    other = c_host.other_python()[1]
    if other is None:
        pytest.skip("no shared libpython of another Python version here")
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    proc = subprocess.run([str(host_exe), str(folder), ident, guid, "1", str(other)],
                          capture_output=True, text=True, env=c_host.empty_env(), timeout=300)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    mine = sys.version.split()[0]
    assert f"this FMU was built for Python {mine}, but the process runs Python 3." \
        in proc.stdout
    assert proc.stderr.count("FMU error: ") == 1, proc.stderr
    assert f"built for Python {mine}, but the process runs Python 3." in proc.stderr


@pytest.mark.skipif(sys.prefix == sys.base_prefix, reason="not running in a virtual environment")
def test_venv_as_pythonhome_is_a_logged_error(host_exe, fmu_path, tmp_path):
    folder, ident, guid = _unpacked(fmu_path("Track"), tmp_path / "fmu")
    env = dict(c_host.empty_env(), PYTHONHOME=sys.prefix)
    proc = c_host.run_host(host_exe, folder, ident, guid, 1, env=env)
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "is a virtual environment" in proc.stdout
    assert "is a virtual environment" in proc.stderr


# ---------------------------------------------------------------------- a raising slave
@pytest.fixture(scope="module")
def raising_fmu(tmp_path_factory) -> Path:
    """Raising.fmu: tests/host/raising_slave.py packed by pythonfmu with our runtime."""
    binary = fmu_build._process_binary()
    if binary is None:
        pytest.skip("no railcosim runtime compiled here (pythonfmu's stock binary)")
    tmp = tmp_path_factory.mktemp("raising")
    shutil.copy(HOST_DIR / "raising_slave.py", tmp / "raising_slave.py")
    script = tmp / "Raising.py"
    script.write_text("from raising_slave import RaisingSlave\n\n\n"
                      "class Raising(RaisingSlave):\n    pass\n")
    code = ("import sys; from pythonfmu.builder import FmuBuilder; "
            "sys.path.insert(0, sys.argv[1]); "
            "FmuBuilder.build_FMU(sys.argv[2], dest=sys.argv[3], project_files=[sys.argv[4]])")
    env = {k: v for k, v in os.environ.items() if k != "RAILCOSIM_TEST_RAISE"}
    subprocess.run([sys.executable, "-c", code, str(tmp), str(script), str(tmp / "out"),
                    str(tmp / "raising_slave.py")], check=True, cwd=tmp, env=env,
                   capture_output=True)
    raw = tmp / "out" / "Raising.fmu"
    final = tmp / "Raising.fmu"
    with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(final, "w") as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename != "binaries/linux64/Raising.so":
                zout.writestr(info, data)
        for name, data in binary.files("linux64", "Raising").items():
            zout.writestr(name, data)
    return final


def test_exception_while_instantiating_reaches_the_logger(raising_fmu, tmp_path, monkeypatch):
    monkeypatch.setenv("RAILCOSIM_TEST_RAISE", "init")
    inst = LoggedFmu(raising_fmu, tmp_path / "u", "raising")
    with pytest.raises(Exception, match="instantiate"):
        inst.fmu.instantiate(loggingOn=False, callbacks=inst.cb)
    assert "RuntimeError: raised while instantiating (test)" in inst.error_text()
    assert "raising_slave.py" in inst.error_text()  # the place it was raised


def test_exception_in_a_setter_names_variable_and_value(raising_fmu, tmp_path):
    inst = LoggedFmu(raising_fmu, tmp_path / "u", "raising").instantiate().initialised()
    with pytest.raises(Exception, match=r"fmi2SetReal failed with status 3 \(error\)"):
        inst.fmu.setReal([inst.vr["x"]], [2.5])
    text = inst.error_text()
    assert "ValueError: x = 2.5 is above 1 (test)" in text
    assert f"value reference {inst.vr['x']} = 2.5" in text
    # the instance stays usable after the error, and frees cleanly
    inst.fmu.setReal([inst.vr["x"]], [0.25])
    inst.fmu.doStep(0.0, 0.1)
    assert inst.fmu.getReal([inst.vr["y"]]) == [0.5]
    inst.fmu.terminate()
    inst.fmu.freeInstance()


def test_exception_in_a_step_reaches_the_logger(raising_fmu, tmp_path):
    inst = LoggedFmu(raising_fmu, tmp_path / "u", "raising").instantiate().initialised()
    inst.fmu.setReal([inst.vr["x"]], [0.5])
    with pytest.raises(Exception, match=r"fmi2DoStep failed with status 3 \(error\)"):
        inst.fmu.doStep(0.0, 0.1)
    assert "ZeroDivisionError: step raised at x = 0.5 (test)" in inst.error_text()
    assert "t = 0 s, h = 0.10000000000000001 s" in inst.error_text()
    inst.fmu.freeInstance()


# ---------------------------------------------------------------------- kernel cache
def _fmpy_run(fmu: Path, unpack: Path, steps: int, env: dict[str, str]):
    return subprocess.run([sys.executable, str(HOST_DIR / "fmpy_host.py"), str(fmu),
                           str(unpack), str(steps)], capture_output=True, text=True, env=env,
                          timeout=600)


def _clean_env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("RAILCOSIM_JIT", "RAILCOSIM_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(extra)
    return env


def test_kernel_cache_survives_a_new_unpack_folder(fmu_path, tmp_path):
    """First run, cold: numpy path and a background compile; second run, new folder:
    the kernels load from the per-user cache, without compiling again."""
    from railcosim.fmus.common import jit

    if not jit.AVAILABLE:
        pytest.skip("numba is not importable")
    cache = tmp_path / "cache"
    env = _clean_env(RAILCOSIM_CACHE_DIR=str(cache))
    fmu = fmu_path("WheelRail")
    first = _fmpy_run(fmu, tmp_path / "unpack_a", 5, env)
    assert first.returncode == 0, first.stdout[-2000:] + first.stderr[-2000:]
    assert "not cached yet" in first.stdout and "contact evaluation: numpy" in first.stdout
    homes = list(cache.glob("railcosim_wheelrail_*"))
    assert len(homes) == 1
    ready = homes[0] / ".kernels-ready"
    deadline = time.monotonic() + 600
    while not ready.is_file() and time.monotonic() < deadline:
        time.sleep(1.0)
    assert ready.is_file(), (homes[0] / "warm.log").read_text(errors="replace")[-2000:]
    compiled = {p: p.stat().st_mtime_ns for p in homes[0].rglob("*.nb[ic]")}
    assert compiled, "numba wrote no cache files"
    second = _fmpy_run(fmu, tmp_path / "unpack_b", 5, env)
    assert second.returncode == 0, second.stdout[-2000:] + second.stderr[-2000:]
    assert "contact evaluation: compiled kernel (numba)" in second.stdout
    assert "not cached yet" not in second.stdout
    assert {p: p.stat().st_mtime_ns for p in homes[0].rglob("*.nb[ic]")} == compiled


def test_no_writable_home_runs_on_numpy_noted_once(fmu_path, tmp_path):
    """HOME below a regular file: no cache folder can be made there, even as root."""
    (tmp_path / "not_a_folder").write_text("")
    env = _clean_env(HOME=str(tmp_path / "not_a_folder" / "home"))
    proc = _fmpy_run(fmu_path("WheelRail"), tmp_path / "unpack", 3, env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert proc.stdout.count("no writable per-user cache") == 1
    assert "contact evaluation: numpy" in proc.stdout
    assert "done" in proc.stdout


# ---------------------------------------------------------------------- stock binary
@pytest.fixture(scope="module")
def stock_track(tmp_path_factory) -> Path:
    """Track.fmu with pythonfmu's binary (as built where no C compiler exists)."""
    from railcosim.fmus.buildtools.registry import spec

    old = os.environ.get("RAILCOSIM_BUILD_WARM")
    os.environ["RAILCOSIM_BUILD_WARM"] = "0"
    try:
        return fmu_build.build_fmu(spec("Track"), tmp_path_factory.mktemp("stock"), binary=None)
    finally:
        if old is None:
            os.environ.pop("RAILCOSIM_BUILD_WARM")
        else:
            os.environ["RAILCOSIM_BUILD_WARM"] = old


def test_stock_binary_exits_cleanly_with_the_host_step(host_exe, stock_track, tmp_path):
    """pythonfmu's binary plus finalizePythonInterpreter() after the last free: exit 0
    (without that step it aborts at exit: benchmarks/crash_counter.py on main)."""
    folder, ident, guid = _unpacked(stock_track, tmp_path / "fmu", native=False)
    assert not c_host.carries_railcosim_runtime(folder, ident)
    env = dict(c_host.host_env(), FMU_HOST_FINALIZE="1")
    for _ in range(3):  # pythonfmu's binary needs libpython preloaded and PYTHONPATH
        proc = c_host.run_host(host_exe, folder, ident, guid, 100, env=env, preload=True)
        assert proc.returncode == 0, proc.stdout[-1000:] + proc.stderr[-1000:]


def test_master_with_the_stock_binary_exits_normally(stock_track, tmp_path):
    """FmuInstance.close calls the stock binary's finalizePythonInterpreter(); the
    process then ends by the interpreter's own teardown, exit code 0."""
    code = ("import sys; from railcosim.orchestrator.cosim.fmu_instance import FmuInstance\n"
            "with FmuInstance(sys.argv[1], 'track') as inst:\n"
            "    inst.setup({})\n"
            "    for k in range(50):\n"
            "        inst.do_step(k * 1e-3, 1e-3)\n"
            "print('closed')\n")
    shutil.copy(stock_track, tmp_path / "Track.fmu")
    for _ in range(3):
        proc = subprocess.run([sys.executable, "-c", code, str(tmp_path / "Track.fmu")],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0 and "closed" in proc.stdout, proc.stderr[-1500:]


def test_stock_binary_sets_gets_and_restores_on_the_python_path(stock_track, tmp_path):
    """pythonfmu's binary calls the slave's get_real/set_real/_get_fmu_state (no shared
    memory): values, a serialised state's restore and a refusal still work there."""
    code = ("import sys, numpy as np\n"
            "from railcosim.orchestrator.cosim.fmu_instance import FmuInstance\n"
            "from railcosim.orchestrator.errors import CoSimulationError\n"
            "s = np.array([40.0, 38.0, 25.0, 23.0, 39.0, 24.0, 31.5])\n"
            "with FmuInstance(sys.argv[1], 'track') as inst:\n"
            "    inst.setup({})\n"
            "    inst.set('s_station', s)\n"
            "    inst.do_step(0.0, 1e-3)\n"
            "    kappa = inst.get('kappa')\n"
            "    state = inst.get_state()\n"
            "    blob = inst.serialize_state(state)\n"
            "    inst.set('s_station', s + 5.0)\n"
            "    inst.do_step(1e-3, 1e-3)\n"
            "    moved = inst.get('kappa')\n"
            "    inst.set_state(inst.deserialize_state(blob), 1e-3)\n"
            "    print('restored', bool((inst.get('kappa') == kappa).all()),\n"
            "          bool((moved != kappa).any()))\n"
            "    try:\n"
            "        inst.set('s_station', s * np.array([1, np.nan, 1, 1, 1, 1, 1]))\n"
            "    except CoSimulationError as exc:\n"
            "        print('refused', exc)\n")
    shutil.copy(stock_track, tmp_path / "Track.fmu")
    proc = subprocess.run([sys.executable, "-c", code, str(tmp_path / "Track.fmu")],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-1500:]
    assert "restored True True" in proc.stdout
    assert "variable s_station[2] = nan is not finite; allowed: a finite value in m" in \
        proc.stdout
