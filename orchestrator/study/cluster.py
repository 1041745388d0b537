"""The Dask cluster a batch runs on: an existing scheduler, or a new local cluster.

:func:`make_client` connects to ``--scheduler`` with a short timeout
(:data:`CONNECT_TIMEOUT_S`) and turns an address that does not answer, or is not
a Dask address at all, into one :class:`~railcosim.orchestrator.errors.ClusterError`
naming it; without an address it starts a ``LocalCluster`` (``processes=True``,
one thread per worker, one worker per core by default, a worker that dies is
retried once: ``distributed.scheduler.allowed-failures = 1``; one task at a time per
worker thread, ``worker-saturation = 1.0``, so that the tasks' priorities decide what
runs next).
"""

from __future__ import annotations

import logging
import os
from typing import Any

from ..errors import ClusterError

#: seconds to wait for an existing scheduler to answer (distributed's default is 30)
CONNECT_TIMEOUT_S = 5.0


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def connect(scheduler: str, timeout_s: float = CONNECT_TIMEOUT_S) -> Any:
    """A Client on the scheduler at ``scheduler``; :class:`ClusterError` if none answers."""
    from distributed import Client  # deferred: dask/distributed (only a batch needs them)

    try:
        return Client(scheduler, timeout=timeout_s)
    except (OSError, TimeoutError) as exc:
        raise ClusterError(
            f"--scheduler {scheduler}: no Dask scheduler answered within {timeout_s:g} s; "
            "start one there (`dask scheduler`) or leave out --scheduler to run on a local "
            "cluster") from exc
    except (ValueError, TypeError) as exc:
        raise ClusterError(f"--scheduler {scheduler!r}: not a scheduler address ({exc}); "
                           "allowed: e.g. tcp://10.0.0.1:8786") from exc


def make_client(workers: int | None = None, scheduler: str | None = None) -> tuple[Any, Any]:
    """``(client, cluster)``: a Client on ``scheduler`` (cluster None), or on a new
    LocalCluster of ``workers`` processes (default :func:`default_workers`)."""
    import dask  # deferred: dask/distributed (only a batch needs them)
    from distributed import Client, LocalCluster  # deferred: dask/distributed

    if scheduler:
        return connect(scheduler), None
    n = workers or default_workers()
    # worker-saturation 1.0: a worker holds only the task it runs, so each free worker
    # takes the highest-priority task left (the longest runs first, no queue behind a
    # long run on one worker while the other idles)
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=n, processes=True, threads_per_worker=1,
                               dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster), cluster
