"""``demo`` and ``reproduce`` build the FMUs first when the default folder has none
(issue 25 item 1: an installed railcosim run from an empty folder)."""

from __future__ import annotations

import pytest

from railcosim.fmus.buildtools import fmu_build
from railcosim.orchestrator.cli import fmus as cli_fmus
from railcosim.orchestrator.study import locations


@pytest.fixture
def fake_build(tmp_path, monkeypatch):
    where = tmp_path / "build" / "fmus"
    calls: list = []

    def build_all(out, names):
        calls.append((out, names))
        out.mkdir(parents=True, exist_ok=True)
        (out / "Track.fmu").write_bytes(b"x")
        return [out / "Track.fmu"]

    monkeypatch.setattr(locations, "default_fmu_dir", lambda: where)
    monkeypatch.setattr(fmu_build, "build_all", build_all)
    return where, calls


def test_builds_into_the_default_folder_once_when_it_holds_no_fmu(fake_build, capsys):
    where, calls = fake_build
    cli_fmus.build_if_missing()
    assert calls == [(where, None)]
    assert f"no FMUs in {where}/ yet: building them first" in capsys.readouterr().err
    cli_fmus.build_if_missing()  # now there is one: nothing is built again
    assert len(calls) == 1


def test_a_failing_build_exits_2_naming_the_cause(tmp_path, monkeypatch, capsys):
    import typer

    monkeypatch.setattr(locations, "default_fmu_dir", lambda: tmp_path / "none")

    def broken(out, names):
        raise fmu_build.FmuBuildError("no C compiler and no pythonfmu binary")

    monkeypatch.setattr(fmu_build, "build_all", broken)
    with pytest.raises(typer.Exit) as exc:
        cli_fmus.build_if_missing()
    assert exc.value.exit_code == 2
    assert "no C compiler and no pythonfmu binary" in capsys.readouterr().err
