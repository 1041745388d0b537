"""SigintGuard: the first SIGINT sets a flag, the second raises, the old handler returns."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from railcosim.orchestrator import interrupt


def _sigint() -> None:
    os.kill(os.getpid(), signal.SIGINT)


@pytest.fixture(autouse=True)
def _sigint_default():
    """Python's own SIGINT handler for each test, whatever the test runner inherited: a
    process started in the background by a non-interactive shell ignores SIGINT, and
    the guard then rightly stays inert (test_an_ignored_sigint_stays_ignored)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_first_sigint_sets_the_flag_second_raises_and_handler_is_restored():
    before = signal.getsignal(signal.SIGINT)
    with interrupt.SigintGuard():
        assert not interrupt.requested()
        _sigint()
        assert interrupt.requested()
        with pytest.raises(KeyboardInterrupt):
            _sigint()
    assert signal.getsignal(signal.SIGINT) is before
    with interrupt.SigintGuard():  # a new outermost guard starts uninterrupted
        assert not interrupt.requested()


def test_nested_guards_share_one_flag():
    with interrupt.SigintGuard():
        with interrupt.SigintGuard():
            _sigint()
        assert interrupt.requested()  # the inner guard's exit keeps it for the caller


def test_an_ignored_sigint_stays_ignored():
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupt.SigintGuard():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            _sigint()
            assert not interrupt.requested()
    finally:
        signal.signal(signal.SIGINT, old)


def test_outside_the_main_thread_the_guard_is_inert():
    seen = []

    def body() -> None:
        with interrupt.SigintGuard():
            seen.append(signal.getsignal(signal.SIGINT))

    before = signal.getsignal(signal.SIGINT)
    t = threading.Thread(target=body)
    t.start()
    t.join()
    assert seen == [before]
