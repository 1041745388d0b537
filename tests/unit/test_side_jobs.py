"""Side jobs of a batch (orchestrator/study/side_jobs.py) on a stand-in Dask client.

The stand-in runs each submitted call at once and hands back a finished future,
so these tests check the bookkeeping (when a job is submitted, what becomes of a
raising job, a Ctrl-C while waiting) without a cluster; the real cluster is in
tests/integration/test_sweep.py (``reproduce`` with its side jobs).
"""

from __future__ import annotations

import pytest

from railcosim.orchestrator import interrupt
from railcosim.orchestrator.study.side_jobs import SideJob, SideJobs


class Done:
    def __init__(self, fn, args):
        self.value, self.error = None, None
        try:
            self.value = fn(*args)
        except Exception as exc:
            self.error = exc

    def done(self):
        return True

    def result(self):
        if self.error is not None:
            raise self.error
        return self.value


class Pending:
    def done(self):
        return False


class Client:
    def __init__(self, pending=()):
        self.submitted: list[str] = []
        self.priorities: dict[str, int] = {}
        self.cancelled: list = []
        self.pending = set(pending)

    def submit(self, fn, *args, key, pure, priority):
        name = key.split("-")[2]
        self.submitted.append(name)
        self.priorities[name] = priority
        return Pending() if name in self.pending else Done(fn, args)

    def cancel(self, futures):
        self.cancelled.extend(futures)


def twice(x):
    return 2 * x


def fails(_x):
    raise RuntimeError("no figure today")


def jobs():
    return SideJobs([SideJob("a", twice, (1,)),
                     SideJob("b", twice, (2,), frozenset({"r1"}), priority=7),
                     SideJob("c", twice, (3,), frozenset({"r1", "r2"})),
                     SideJob("d", fails, (4,), frozenset({"r2"}))])


def test_a_job_is_submitted_once_its_runs_are_done():
    side, client = jobs(), Client()
    side.start(client)
    assert client.submitted == ["a"]
    side.run_done(client, "r1")
    assert client.submitted == ["a", "b"] and client.priorities["b"] == 7
    side.run_done(client, "r2")
    side.run_done(client, "r2")  # a run reported twice submits nothing twice
    assert client.submitted == ["a", "b", "c", "d"]
    side.wait(client)
    assert side.results == {"a": 2, "b": 4, "c": 6}
    assert side.errors == {"d": "RuntimeError: no figure today"}


def test_runs_kept_from_an_earlier_batch_count_as_done():
    side, client = jobs(), Client()
    side.start(client, done=["r1", "r2"])
    assert sorted(client.submitted) == ["a", "b", "c", "d"]


def test_wait_runs_the_jobs_whose_runs_were_not_in_the_batch():
    side, client = jobs(), Client()
    side.start(client)
    side.wait(client)
    assert sorted(client.submitted) == ["a", "b", "c", "d"]
    assert side.results == {"a": 2, "b": 4, "c": 6}


def test_a_ctrl_c_while_waiting_cancels_what_is_not_done(monkeypatch):
    side, client = jobs(), Client(pending={"c"})
    side.start(client, done=["r1", "r2"])
    monkeypatch.setattr(interrupt, "requested", lambda: True)
    side.wait(client)
    assert len(client.cancelled) == 1 and side.errors["c"] == "interrupted"
    assert "c" not in side.results


def test_cancel_cancels_only_unfinished_jobs():
    side, client = jobs(), Client(pending={"a"})
    side.start(client, done=["r1"])
    side.cancel(client)
    assert len(client.cancelled) == 1


def test_duplicate_keys_are_refused():
    with pytest.raises(ValueError, match="duplicate side job keys: a"):
        SideJobs([SideJob("a", twice), SideJob("a", twice)])
