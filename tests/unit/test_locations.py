"""Where the scenarios and built FMUs are found (orchestrator/study/locations.py)."""

from __future__ import annotations

from pathlib import Path

from railcosim.orchestrator.study import locations

REPO = Path(__file__).resolve().parents[2]


def test_from_any_folder_the_papers_scenarios_are_the_packaged_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    paper = locations.paper_dir()
    assert paper.is_absolute() and paper.is_dir()
    assert sorted(p.name for p in paper.glob("*.toml")) == sorted(
        p.name for p in (REPO / "scenarios" / "paper").glob("*.toml"))


def test_a_working_directorys_own_folders_come_first(tmp_path, monkeypatch):
    (tmp_path / "scenarios" / "paper").mkdir(parents=True)
    (tmp_path / "build" / "fmus").mkdir(parents=True)
    monkeypatch.chdir(tmp_path)
    assert locations.paper_dir() == Path("scenarios/paper")
    assert locations.default_fmu_dir() == Path("build/fmus")


def test_installed_the_fmus_are_where_railcosim_build_writes_them(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(locations, "source_tree", lambda: None)
    assert locations.default_fmu_dir() == Path("build/fmus")
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert locations.default_fmu_dir() == REPO / "build" / "fmus"  # this checkout's
