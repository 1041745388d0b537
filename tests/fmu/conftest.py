"""Fixtures of the FMU tests: the C host of tests/host/fmu_host.c, compiled once."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))
import c_host  # noqa: E402


@pytest.fixture(scope="session")
def host_exe(tmp_path_factory):
    """The compiled C host (skips where it cannot run: c_host.supported)."""
    why = c_host.supported()
    if why:
        pytest.skip(why)
    return c_host.compile_host(tmp_path_factory.mktemp("c_host"))
