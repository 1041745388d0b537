"""Optional compiled kernels for the per-step path (docs/orchestrator.md "Performance").

The FMUs run in the host's Python. When numba is importable there (it is a
dependency of railcosim, so it is in railcosim's own environment), the per-step
kernels are compiled to machine code on first use and cached on disk beside the
extracted FMU sources (``cache=True``). Without numba, or with the environment
variable ``RAILCOSIM_JIT=0``, every FMU uses its numpy implementation instead:
the same equations, slower. Both paths are tested against each other.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None

#: numba is importable in this interpreter
AVAILABLE = _numba is not None


def enabled() -> bool:
    """Compiled kernels are used: numba is importable and ``RAILCOSIM_JIT`` is not ``0``."""
    return AVAILABLE and os.environ.get("RAILCOSIM_JIT", "1").strip() != "0"


def njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``numba.njit(cache=True)`` (no fastmath: IEEE arithmetic as numpy's), or ``fn`` as is.

    Without numba the decorated function stays plain Python; callers choose the
    numpy implementation instead (:func:`enabled`), so it is never run that way on
    the step path.
    """
    if _numba is None:
        return fn
    return _numba.njit(cache=True, nogil=True)(fn)
