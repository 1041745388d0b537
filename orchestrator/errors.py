"""railcosim's error classes: each message says where, got, allowed."""

from __future__ import annotations


class RailcosimError(Exception):
    """Base class of every error railcosim raises on purpose."""


class ScenarioError(RailcosimError, ValueError):
    """A scenario file or value is invalid; lists every problem found."""


class InterfaceError(RailcosimError):
    """An FMU does not provide what its role requires (names each variable)."""


class CoSimulationError(RailcosimError):
    """An FMU call failed during a run (names instance, FMI function, t and h)."""


class SweepError(RailcosimError, ValueError):
    """A sweep definition (``--vary`` key, value or range) is invalid; lists every problem."""


class ClusterError(RailcosimError):
    """The Dask scheduler given by ``--scheduler`` cannot be reached or used."""
