"""Shared fixtures: built FMUs and the reference data in ../shared."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: ``../shared``; RAILCOSIM_SHARED_DIR points elsewhere (a worktree not beside it)
SHARED = Path(os.environ.get("RAILCOSIM_SHARED_DIR", REPO.parent / "shared"))
BUILT = REPO / "build" / "fmus"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """``../shared`` beside the repository; tests needing it skip when absent."""
    if not SHARED.is_dir():
        pytest.skip("../shared (reference data) is not present beside the repository")
    return SHARED


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory: pytest.TempPathFactory):
    """``fmu_path("Track")``: the built FMU.

    build/fmus/<id>.fmu when it is newer than every source it bundles (``make test``
    builds first), else a fresh build into a temporary folder.
    """
    from railcosim.fmus.buildtools.fmu_build import FMUS_DIR, build_fmu
    from railcosim.fmus.buildtools.registry import spec

    cache: dict[str, Path] = {}

    def newest_source(identifier: str) -> float:
        roots = (FMUS_DIR / "common", FMUS_DIR / "runtime", FMUS_DIR / spec(identifier).package)
        return max(f.stat().st_mtime for r in roots for f in r.rglob("*")
                   if f.suffix in (".py", ".c", ".h"))

    def get(identifier: str) -> Path:
        if identifier not in cache:
            built = BUILT / f"{identifier}.fmu"
            if built.is_file() and built.stat().st_mtime >= newest_source(identifier):
                cache[identifier] = built
            else:
                out = tmp_path_factory.mktemp(f"fmu_{identifier}")
                cache[identifier] = build_fmu(spec(identifier), out)
        return cache[identifier]

    return get


@pytest.fixture(scope="session")
def fmu_dir(fmu_path, tmp_path_factory) -> Path:
    """One folder holding the three built FMUs of a run (``--fmu-dir``): build/fmus/ when
    they are current, else a fresh build of all three together."""
    paths = {k: fmu_path(k) for k in ("Track", "WheelRail", "Vehicle")}
    if len({p.parent for p in paths.values()}) == 1:
        return next(iter(paths.values())).parent
    from railcosim.fmus.buildtools.fmu_build import build_all

    out = tmp_path_factory.mktemp("fmus_together")
    build_all(out, list(paths))
    return out
