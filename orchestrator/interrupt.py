"""Ctrl-C as a request to stop between steps, not an exception inside an FMU.

A pythonfmu FMU runs in the host's interpreter, so a ``KeyboardInterrupt``
raised by Python's default SIGINT handler lands wherever the main thread happens
to be: often inside an FMU's ``do_step`` or state capture, which then reports a
fatal FMI status and can leave the instance unusable. :class:`SigintGuard`
replaces that handler while a run is going: the first SIGINT only sets a flag,
which the master's step loop (and the reference solver's, and the batch
client's) reads between steps through :func:`requested`; the run then stops at
the last accepted step and its results are written as incomplete. A second
SIGINT raises ``KeyboardInterrupt`` at once (the user insists).

The previous handler is restored on leaving the guard. Outside the main thread
(a Dask worker's executor, a test runner's thread) signal handlers cannot be
installed, and a process that ignores SIGINT (started in the background by a
non-interactive shell, ``nohup``) keeps ignoring it; the guard is then inert and
:func:`requested` stays False.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType
from typing import Any

#: Exit code of a command stopped by SIGINT (128 + signal number, as shells report it).
EXIT_INTERRUPTED = 130

_STATE = {"active": 0, "requested": False}


def requested() -> bool:
    """True once SIGINT has arrived inside an active :class:`SigintGuard`."""
    return bool(_STATE["requested"])


def request() -> None:
    """Ask the running loop to stop (what the first SIGINT does; also for tests)."""
    _STATE["requested"] = True


def interrupted_message(t_s: float) -> str:
    """The ``error`` text of a run stopped by SIGINT at simulated time ``t_s``."""
    return f"interrupted at t = {t_s:.6g} s"


class SigintGuard:
    """Context manager: SIGINT sets :func:`requested` instead of raising (module docstring).

    Nested guards share one flag; the flag is cleared when the outermost guard is
    entered, so a new command starts uninterrupted.
    """

    def __init__(self) -> None:
        self._old: Any = None
        self._installed = False

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        if _STATE["requested"]:
            raise KeyboardInterrupt
        _STATE["requested"] = True

    def __enter__(self) -> SigintGuard:
        if _STATE["active"] == 0:
            _STATE["requested"] = False
        _STATE["active"] += 1
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN):
            self._old = signal.signal(signal.SIGINT, self._handler)
            self._installed = True
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._old)
            self._installed = False
        _STATE["active"] -= 1
