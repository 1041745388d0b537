"""The build is reproducible and the interface document is current."""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

from railcosim.fmus.buildtools.fmu_build import build_fmu
from railcosim.fmus.buildtools.interfaces_doc import render
from railcosim.fmus.buildtools.registry import spec

REPO = Path(__file__).resolve().parents[2]


def _entries(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as z:
        return {n: z.read(n) for n in z.namelist()}


def test_two_builds_differ_only_in_the_generation_date(tmp_path):
    a = _entries(build_fmu(spec("Track"), tmp_path / "a"))
    b = _entries(build_fmu(spec("Track"), tmp_path / "b"))
    assert a.keys() == b.keys()
    date = re.compile(rb'generationDateAndTime="[^"]*"')
    for name in a:
        if name == "modelDescription.xml":
            assert date.sub(b"", a[name]) == date.sub(b"", b[name])
        else:
            assert a[name] == b[name], name
    guid = re.compile(rb'guid="(\{[0-9a-f-]+\})"')
    assert guid.search(a["modelDescription.xml"]).group(1) == \
        guid.search(b["modelDescription.xml"]).group(1)


def test_interfaces_document_is_current():
    text = (REPO / "docs" / "interfaces.md").read_text()
    assert render(text) == text, "run `railcosim docs-interfaces`"


def test_two_builds_of_one_fmu_run_side_by_side_in_one_process(tmp_path, monkeypatch):
    """A second build of WheelRail (other sources: another runtime package) loaded after
    the first one was closed and its folder removed runs its own code: the entry
    module is named per build (``fmu_build.entry_script_name``), so Python's module
    cache cannot hand it the first build's classes (they would look for their contact
    tables in the removed folder)."""
    import railcosim.fmus.buildtools.fmu_build as fb
    from railcosim.orchestrator.cosim.fmu_instance import FmuInstance

    first = build_fmu(spec("WheelRail"), tmp_path / "first")
    real = fb.runtime_package
    monkeypatch.setattr(fb, "runtime_package", lambda s: real(s) + "b")  # "other sources"
    second = build_fmu(spec("WheelRail"), tmp_path / "second")
    monkeypatch.setattr(fb, "runtime_package", real)
    with zipfile.ZipFile(first) as a, zipfile.ZipFile(second) as b:
        assert a.read("resources/slavemodule.txt") != b.read("resources/slavemodule.txt")
    for path in (first, second):
        inst = FmuInstance(path, path.parent.name)
        try:
            inst.setup({"profile_pair": "new_aar"})
            assert list(inst.get("mode")) == [0, 0, 0, 0]
        finally:
            inst.close()
