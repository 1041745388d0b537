"""Optional compiled kernels for the per-step path (docs/orchestrator.md "Performance").

The FMUs run in the host's Python. When numba is importable there (it is a
dependency of railcosim, so it is in railcosim's own environment), the per-step
kernels are compiled to machine code and cached on disk by numba
(``cache=True``). Without numba, or with the environment variable
``RAILCOSIM_JIT=0``, every FMU uses its numpy implementation instead: the same
equations, slower. Both paths are tested against each other.

Inside an FMU (this module is then ``railcosim_<fmu>_<digest>.common.jit``) the
package lives in a per-user cache folder (``runtime/kernel_cache.py``, copied
into the FMU as ``_kernel_cache``), so numba's cache survives a new unpack
folder. There the default (``RAILCOSIM_JIT`` unset) uses the kernels only once
they load from that cache and otherwise the numpy path while a background
process compiles them: a run never pays the compile (docs/interfaces.md, "Cold
start"). ``RAILCOSIM_JIT=1`` uses the kernels regardless, compiling in the
process if needed. From the source tree (tests, tools) the kernels are used
whenever numba is importable, as before.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from types import ModuleType
from typing import Any

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None

#: numba is importable in this interpreter
AVAILABLE = _numba is not None


def _kernel_cache() -> ModuleType | None:
    """The FMU package's kernel-cache state, or None when running from the source tree."""
    root = sys.modules.get(__name__.split(".")[0])
    return getattr(root, "_kernel_cache", None)


def mode() -> str:
    """``RAILCOSIM_JIT``: ``0`` (numpy), ``1`` (kernels, compiling if needed) or ``auto``."""
    value = os.environ.get("RAILCOSIM_JIT", "").strip()
    return value if value in ("0", "1") else "auto"


def enabled() -> bool:
    """Use the compiled kernels now (see the module docstring for the rules)."""
    chosen = mode()
    if not AVAILABLE or chosen == "0":
        return False
    cache = _kernel_cache()
    if cache is None or chosen == "1":
        return True
    return bool(cache.kernels_ready())


def take_note() -> tuple[str, bool] | None:
    """A one-time note ``(text, is_warning)`` on the kernel cache (none writable, or
    compiling in the background)."""
    cache = _kernel_cache()
    return cache.take_note() if cache is not None else None


def njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``numba.njit(cache=True)`` (no fastmath: IEEE arithmetic as numpy's), or ``fn`` as is.

    Without numba the decorated function stays plain Python; callers choose the
    numpy implementation instead (:func:`enabled`), so it is never run that way on
    the step path. Inside an FMU without a per-user cache the kernels are not
    cached on disk (numba would refuse a read-only folder at decoration time).
    """
    if _numba is None:
        return fn
    cache = _kernel_cache()
    return _numba.njit(cache=cache is None or cache.HOME is not None, nogil=True)(fn)


def jitable(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` itself, also compiled inline into any :func:`njit` kernel that calls it.

    The one form of a formula that both paths run: written in array-agnostic numpy
    style (ufuncs such as ``np.cos``, ``np.minimum``; no ``np.where``, which numba
    returns as a 0-d array for scalars), it is called with arrays by a numpy
    implementation (as plain Python: no dispatch cost) and with scalars by the
    kernels (``numba.extending.register_jitable``). numba keys a kernel's on-disk
    cache on the kernel's own file: after editing a helper in a source tree,
    delete that kernel's ``__pycache__/<module>*.nb*`` (a built FMU compiles anew).
    """
    if _numba is None:
        return fn
    # deferred: numba (optional: absent or RAILCOSIM_JIT=0)
    from numba.extending import register_jitable

    return register_jitable(fn)
