"""Jobs that share a batch's cluster with its runs: analyses and figures of the study.

A :class:`SideJob` is a picklable call (a module-level function and its
arguments) that needs some runs of the batch to have finished first
(``needs``: run ids; empty: none). :class:`SideJobs` submits each job to the
batch's Dask client as soon as its runs are done (:func:`~.sweep.execute` calls
:meth:`SideJobs.start` once the cluster is up and :meth:`SideJobs.run_done` as
each run finishes), so the jobs fill the cores the runs leave idle instead of
running one after the other in the client once the batch is over. A run that
failed counts as done: a job reads what its runs left and says when something
is missing.

After the runs, :meth:`SideJobs.wait` collects every job. A job that raises, or
whose worker dies, is an entry of :attr:`SideJobs.errors` (never an exception
here): the caller then computes that piece itself or reports it missing. A
Ctrl-C while waiting cancels the jobs not yet finished and returns; the caller
sees :func:`~railcosim.orchestrator.interrupt.requested`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from .. import interrupt

POLL_S = 0.2  #: how often :meth:`SideJobs.wait` looks for finished jobs (and a Ctrl-C) [s]


@dataclass(frozen=True)
class SideJob:
    """``fn(*args)`` on a worker once every run of ``needs`` has finished.

    ``priority``: Dask's (higher first, against the runs' own priorities).
    """

    key: str
    fn: Callable[..., Any]
    args: tuple[Any, ...] = ()
    needs: frozenset[str] = frozenset()
    priority: int = 0


@dataclass
class SideJobs:
    """The side jobs of one batch: submitted as their runs finish, then collected."""

    jobs: Sequence[SideJob]
    results: dict[str, Any] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    _done: set[str] = field(default_factory=set)
    _futures: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        keys = [j.key for j in self.jobs]
        dup = sorted({k for k in keys if keys.count(k) > 1})
        if dup:
            raise ValueError(f"duplicate side job keys: {', '.join(dup)}")

    def start(self, client: Any, done: Iterable[str] = ()) -> None:
        """Submit the jobs whose runs are all in ``done`` (kept from an earlier batch)."""
        self._done.update(done)
        self._submit_ready(client)

    def run_done(self, client: Any, run_id: str) -> None:
        """Record that ``run_id`` finished (ok or failed); submit what now can run."""
        self._done.add(run_id)
        self._submit_ready(client)

    def _submit_ready(self, client: Any) -> None:
        for job in self.jobs:
            if job.key not in self._futures and job.needs <= self._done:
                self._futures[job.key] = client.submit(
                    job.fn, *job.args, key=f"railcosim-side-{job.key}-{time.time_ns()}",
                    pure=False, priority=job.priority)

    def wait(self, client: Any) -> None:
        """Wait for every job (submitting those whose runs never came: their runs were not
        in the batch); fill :attr:`results` and :attr:`errors`."""
        self._done.update(n for job in self.jobs for n in job.needs)
        self._submit_ready(client)
        pending = dict(self._futures)
        while pending:
            for key in [k for k, f in pending.items() if f.done()]:
                self._collect(key, pending.pop(key))
            if not pending or interrupt.requested():
                break
            time.sleep(POLL_S)
        if pending:  # Ctrl-C: what is not done is not waited for
            client.cancel(list(pending.values()))
            for key in pending:
                self.errors[key] = "interrupted"

    def _collect(self, key: str, future: Any) -> None:
        try:
            self.results[key] = future.result()
        except Exception as exc:  # a raising job or a dead worker: the caller falls back
            self.errors[key] = f"{type(exc).__name__}: {exc}"

    def cancel(self, client: Any) -> None:
        """Cancel every job submitted and not finished (the batch was interrupted)."""
        waiting = [f for f in self._futures.values() if not f.done()]
        if waiting:
            client.cancel(waiting)
