"""Persistent unpacked FMU folders (orchestrator/cosim/fmu_unpack.py), keyed by content."""

from __future__ import annotations

import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from railcosim.orchestrator.cosim.fmu_unpack import (
    remove_stale_unpacked,
    shared_unpack,
    unpack_folder,
)

GUID = "{1e28aceb-65ba-582b-8cfd-c76d3f3c6204}"


def fake_fmu(folder: Path, name: str = "Model", model: str = "x = 1\n") -> Path:
    """An archive with one resource; every build has the same GUID, as a hand-edited
    FMU or a vendor's update may."""
    path = folder / f"{name}.fmu"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", f'<fmiModelDescription guid="{GUID}"/>')
        zf.writestr("resources/pkg/model.py", model)
    return path


def test_unpacks_once_and_reuses_the_folder(tmp_path):
    fmu = fake_fmu(tmp_path)
    first = shared_unpack(fmu)
    assert first == unpack_folder(fmu) and first.parent == tmp_path
    assert (first / "resources/pkg/model.py").read_text() == "x = 1\n"
    # what a run leaves there (numba's cache) survives the next instance
    (first / "resources/pkg/__pycache__").mkdir()
    marker = first / "resources/pkg/__pycache__/kernel.nbi"
    marker.write_text("cache")
    assert shared_unpack(fmu) == first and marker.read_text() == "cache"


def test_concurrent_unpacking_gives_one_complete_folder(tmp_path):
    fmu = fake_fmu(tmp_path)
    with ThreadPoolExecutor(8) as pool:
        got = set(pool.map(lambda _: shared_unpack(fmu), range(16)))
    assert got == {unpack_folder(fmu)}
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["Model.fmu", unpack_folder(fmu).name])  # no temporary folder left behind


def test_an_fmu_replaced_in_place_with_the_same_guid_runs_its_own_content(tmp_path):
    """The old unpacked copy is neither reused nor kept; another FMU's folder stays."""
    fmu = fake_fmu(tmp_path)
    old = shared_unpack(fmu)
    other = shared_unpack(fake_fmu(tmp_path, "Model.v2"))  # a stem that begins alike
    fake_fmu(tmp_path, model="x = 2\n")  # same name, same GUID, other bytes
    new = shared_unpack(fmu)
    assert new != old and (new / "resources/pkg/model.py").read_text() == "x = 2\n"
    assert not old.exists() and other.is_dir()
    assert shared_unpack(fmu) == new  # and reused from now on


def test_build_removes_the_folders_of_earlier_contents_and_of_the_guid_layout(tmp_path):
    fmu = fake_fmu(tmp_path)
    current = shared_unpack(fmu)
    guid_keyed = tmp_path / ".Model.1e28aceb-65ba-582b-8cfd-c76d3f3c6204"  # before the hash
    guid_keyed.mkdir()
    unpacking = tmp_path / ".Model.unpacking.abc123"  # another process is unpacking
    unpacking.mkdir()
    fake_fmu(tmp_path, model="x = 3\n")
    remove_stale_unpacked(fmu)
    assert not current.exists() and not guid_keyed.exists() and unpacking.is_dir()


def test_unwritable_folder_falls_back_to_none(tmp_path, monkeypatch):
    fmu = fake_fmu(tmp_path)

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(tmp_path))

    monkeypatch.setattr("railcosim.orchestrator.cosim.fmu_unpack.tempfile.mkdtemp", refuse)
    assert shared_unpack(fmu) is None
