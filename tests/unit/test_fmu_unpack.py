"""Persistent unpacked FMU folders (orchestrator/engine/fmu_unpack.py)."""

from __future__ import annotations

import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from railcosim.orchestrator.engine.fmu_unpack import (
    remove_stale_unpacked,
    shared_unpack,
    unpack_folder,
)

GUID = "{1e28aceb-65ba-582b-8cfd-c76d3f3c6204}"


def fake_fmu(folder: Path, name: str = "Model") -> Path:
    path = folder / f"{name}.fmu"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", "<fmiModelDescription/>")
        zf.writestr("resources/pkg/model.py", "x = 1\n")
    return path


def test_unpacks_once_and_reuses_the_folder(tmp_path):
    fmu = fake_fmu(tmp_path)
    first = shared_unpack(fmu, GUID)
    assert first == unpack_folder(fmu, GUID) and first.parent == tmp_path
    assert (first / "resources/pkg/model.py").read_text() == "x = 1\n"
    # what a run leaves there (numba's cache) survives the next instance
    (first / "resources/pkg/__pycache__").mkdir()
    marker = first / "resources/pkg/__pycache__/kernel.nbi"
    marker.write_text("cache")
    assert shared_unpack(fmu, GUID) == first and marker.read_text() == "cache"


def test_concurrent_unpacking_gives_one_complete_folder(tmp_path):
    fmu = fake_fmu(tmp_path)
    with ThreadPoolExecutor(8) as pool:
        got = set(pool.map(lambda _: shared_unpack(fmu, GUID), range(16)))
    assert got == {unpack_folder(fmu, GUID)}
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["Model.fmu", unpack_folder(fmu, GUID).name])  # no temporary folder left behind


def test_a_new_build_gets_a_new_folder_and_stale_ones_are_removed(tmp_path):
    fmu = fake_fmu(tmp_path)
    old = shared_unpack(fmu, GUID)
    new_guid = "{00000000-0000-5000-8000-000000000001}"
    new = shared_unpack(fmu, new_guid)
    assert new != old and old.is_dir()
    other = shared_unpack(fake_fmu(tmp_path, "Other"), GUID)
    remove_stale_unpacked(fmu, new_guid)
    assert new.is_dir() and not old.exists() and other.is_dir()


def test_unwritable_folder_falls_back_to_none(tmp_path, monkeypatch):
    fmu = fake_fmu(tmp_path)

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(tmp_path))

    monkeypatch.setattr("railcosim.orchestrator.engine.fmu_unpack.tempfile.mkdtemp", refuse)
    assert shared_unpack(fmu, GUID) is None
