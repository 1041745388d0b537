"""``pip install .`` in a fresh venv pulls what running needs and no test or lint tool.

pip resolves the install without doing it (``--dry-run --report``); the test
reads the list of distributions it would install. cmake is there because FMPy
itself requires it (FMPy's own metadata), not because railcosim asks for it.
"""

from __future__ import annotations

import json
import subprocess
import venv
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TOOLS = {"pytest", "ruff", "libcosimpy"}


@pytest.mark.slow
def test_plain_install_pulls_no_test_tool(tmp_path):
    venv.create(tmp_path / "venv", with_pip=True)
    python = tmp_path / "venv" / "bin" / "python"
    report = tmp_path / "report.json"
    proc = subprocess.run([str(python), "-m", "pip", "install", "--quiet", "--dry-run",
                           "--ignore-installed", "--report", str(report), str(REPO)],
                          capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        pytest.skip(f"pip could not resolve the install here: {proc.stderr.strip()[-300:]}")
    items = json.loads(report.read_text())["install"]
    names = {i["metadata"]["name"].lower(): i["metadata"] for i in items}
    assert "railcosim" in names and "fmpy" in names
    assert not TOOLS & set(names), sorted(TOOLS & set(names))
    if "cmake" in names:  # only through FMPy's own requirements
        wanting = [n for n, md in names.items()
                   if any(r.lower().startswith("cmake") and "extra ==" not in r
                          for r in md.get("requires_dist") or [])]
        assert wanting == ["fmpy"], wanting
    extras = names["railcosim"].get("requires_dist") or []
    assert any(r.startswith("pytest") and 'extra == "dev"' in r for r in extras)
    assert any(r.startswith("libcosimpy") and 'extra == "libcosim"' in r for r in extras)
