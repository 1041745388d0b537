"""The module paths of railcosim 0.1.0, before ``orchestrator/`` was cut into sub-packages.

``import railcosim.orchestrator.runner`` (and every other flat module path of
:data:`MOVED`) still works: it gives the module at its new place itself (the
same module object, so classes, functions and monkeypatching are shared) and
warns with a :class:`DeprecationWarning` naming the new path. No code of the
repository uses the old paths (``tests/unit/test_orchestrator_imports.py``);
they are kept for scripts written against 0.1.0 and go with the next minor
release. ``railcosim.orchestrator.report`` and ``railcosim.orchestrator.cli``
are packages now, so those two old modules have no alias: their names are in
``report.scoring`` / ``report.document`` and ``cli`` (docs/orchestrator.md, "Layout").
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from collections.abc import Mapping, Sequence
from types import MappingProxyType, ModuleType

PACKAGE = __name__.rpartition(".")[0]

_ENGINE = ("master", "step_policies", "observers", "statistics", "fmu_instance", "fmu_unpack",
           "system", "connections", "interface_check", "interfaces_doc", "column_units")
_ENGINES = ("reference_solver", "libcosim_cosim", "libcosim_driver", "libcosim_engine",
            "libcosim_runner", "container_export")
_STUDY = ("scenario", "runner", "sweep", "reproduce", "ssp", "stability", "stability_checks",
          "stability_nonlinear", "stability_run")
_CLI = ("contact_table", "export_fmu", "fmus", "reproduce", "run", "ssp", "stability",
        "sweep", "track_demo", "common")

#: old module (relative to ``railcosim.orchestrator``) -> its place now
MOVED: Mapping[str, str] = MappingProxyType({
    **{m: f"engine.{m}" for m in _ENGINE},
    **{m: f"engines.{m}" for m in _ENGINES},
    **{m: f"study.{m}" for m in _STUDY},
    "results": "report.results", "plots": "report.plots",
    "paper_targets": "report.paper_targets", "report_blocks": "report.blocks",
    "report_figures": "report.figures", "report_html": "report.html_page",
    "report_stability": "report.stability_section",
    **{f"cli_{m}": f"cli.{m}" for m in _CLI},
    "output_check": "cli.output_check",
})


def _importer_level() -> int:
    """The ``stacklevel`` of the first frame outside the import system and this module
    (the line with the ``import``), counted from the caller."""
    frame, level = sys._getframe(1), 1
    while frame.f_back is not None and (frame.f_code.co_filename.startswith("<frozen")
                                        or frame.f_code.co_filename == __file__):
        frame, level = frame.f_back, level + 1
    return level


class _Alias(importlib.abc.Loader):
    """Loads an old path as the module at its new place."""

    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        warnings.warn(f"{spec.name} moved to {self.new}; import it from there "
                      "(the old path goes with the next minor release)",
                      DeprecationWarning, stacklevel=_importer_level())
        module = importlib.import_module(self.new)
        self._spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        module.__spec__ = self._spec  # the import system set the alias's spec on it


class _Finder(importlib.abc.MetaPathFinder):
    """Finds the old paths of :data:`MOVED` (nothing else)."""

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        old = fullname[len(PACKAGE) + 1:] if fullname.startswith(PACKAGE + ".") else None
        if old not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, _Alias(f"{PACKAGE}.{MOVED[old]}"))


def install() -> None:
    """Make the old paths importable (once per process)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())
