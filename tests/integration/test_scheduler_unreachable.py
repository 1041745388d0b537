"""``--scheduler`` at an address where no Dask scheduler listens: one line, exit 2.

The address is a port of this machine just closed (nothing listens: the connection is
refused at once), so the command must give up after the short connect timeout
(``cluster.CONNECT_TIMEOUT_S``), not distributed's 30 s, and print no traceback.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from railcosim.orchestrator.errors import ClusterError
from railcosim.orchestrator.study.cluster import CONNECT_TIMEOUT_S, connect

REPO = Path(__file__).resolve().parents[2]
RAILCOSIM = Path(sys.executable).parent / "railcosim"
SCENARIO = REPO / "scenarios" / "paper" / "spiral_25ft.toml"


def closed_address() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return f"tcp://127.0.0.1:{port}"


def test_connect_gives_up_after_its_timeout_naming_the_address():
    address = closed_address()
    t0 = time.perf_counter()
    with pytest.raises(ClusterError, match=f"--scheduler {address}: no Dask scheduler"):
        connect(address, timeout_s=1.0)
    assert time.perf_counter() - t0 < 10.0  # distributed's own default waits 30 s


def test_an_address_that_is_not_one_is_named():
    with pytest.raises(ClusterError, match="not a scheduler address"):
        connect("nonsense")


@pytest.mark.parametrize("args", [
    ["sweep", str(SCENARIO), "--vary", "track.spiral=25ft,50ft"],
    ["reproduce", "--only", "spiral_25ft"],
], ids=["sweep", "reproduce"])
def test_cli_prints_one_line_and_exits_2(args, tmp_path):
    address = closed_address()
    proc = subprocess.run([str(RAILCOSIM), *args, "--out", str(tmp_path / "out"),
                           "--scheduler", address], capture_output=True, text=True,
                          timeout=60 + 2 * CONNECT_TIMEOUT_S, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert lines == [f"railcosim {args[0]}: --scheduler {address}: no Dask scheduler answered "
                     f"within {CONNECT_TIMEOUT_S:g} s; start one there (`dask scheduler`) or "
                     "leave out --scheduler to run on a local cluster"], proc.stderr[-2000:]
