"""The engines a run can use, by name: the one list the CLI (``railcosim run --engine``,
its help), the scenario schema (``[run] engine``, a scenario's default) and the
runner (:func:`~railcosim.orchestrator.study.runner.run_scenario`) read.

Each :class:`EngineEntry` holds the :class:`~.base.Engine`, its one-line description,
the optional package it needs (``pip install 'railcosim[<extra>]'``) and whether it
reports its simulated time through the observers' ``on_time`` (its own clock) rather
than railcosim's master's ``on_step``. docs/orchestrator.md, "Engines".
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType

from ..errors import RailcosimError
from .base import Engine


@dataclass(frozen=True)
class EngineEntry:
    """One engine of the registry; ``needs``: the importable name of the optional
    package it needs and ``extra`` the project's extra that installs it."""

    name: str
    description: str
    #: ``module:Class`` (relative to this package) of the engine, made on first use
    factory: str
    needs: str | None = None
    extra: str | None = None
    #: progress comes as ``on_time(t_s)`` calls (the engine keeps its own time)
    reports_time: bool = False

    @cached_property
    def engine(self) -> Engine:
        """The engine, its module imported on first use: the registry is read by the
        CLI's start-up and the scenario schema, which must not pay for the engines'
        modules (the master with fmpy and numpy; numba and scipy behind the reference
        solver)."""
        module, cls = self.factory.split(":")
        return getattr(importlib.import_module(module, __package__), cls)()


#: The default engine of a run whose scenario names none.
DEFAULT_ENGINE = "cosim"

ENGINES: Mapping[str, EngineEntry] = MappingProxyType({e.name: e for e in (
    EngineEntry("cosim", "railcosim's master: the step policy, contact mode changes located "
                "by rollback", ".cosim_engine:CosimEngine"),
    EngineEntry("reference", "the in-process reference solver (model.md §4.3), no FMUs "
                "stepped", ".reference_engine:ReferenceEngine", reports_time=True),
    EngineEntry("libcosim", "libcosim's fixed-step master, from the SSP",
                ".libcosim_engine:LibcosimEngine",
                needs="libcosimpy", extra="libcosim", reports_time=True),
)})


def engine_entry(name: str) -> EngineEntry:
    """The registry's entry ``name``; a :class:`RailcosimError` naming the allowed ones
    for any other name."""
    try:
        return ENGINES[name]
    except KeyError:
        raise RailcosimError(f"engine {name!r}; allowed: "
                             + ", ".join(repr(n) for n in ENGINES)) from None


def unavailable(entry: EngineEntry) -> str | None:
    """Why ``entry`` cannot run in this environment (its optional package is not
    installed), or None."""
    if entry.needs is None or importlib.util.find_spec(entry.needs) is not None:
        return None
    return (f"engine {entry.name!r} needs the optional package {entry.needs}, which is not "
            f"installed (pip install 'railcosim[{entry.extra or entry.needs}]')")


def help_text() -> str:
    """``--engine``'s help: each engine's name and description."""
    return "; ".join(f"{e.name}: {e.description}" for e in ENGINES.values())
