"""The errors the in-process analyses raise on purpose (each message: where, got, allowed).

They derive from ``ValueError`` only: the analyses know nothing of the orchestrator,
whose callers catch these and raise their own classes with the same message
(``railcosim.orchestrator.engines.reference_system``, ``study/stability_run.py``).
"""

from __future__ import annotations


class AnalysisError(ValueError):
    """Base class of the analyses' own errors."""


class ReferenceInputError(AnalysisError):
    """The reference solver cannot run as asked (a parameter name, the end time)."""


class StabilityError(AnalysisError):
    """A stability analysis that cannot be made as asked (bad range, reading...)."""
