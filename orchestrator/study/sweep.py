"""Parameter sweeps and batches of runs on Dask distributed, resumable and fault tolerant.

A batch is a list of :class:`RunTask` (scenario file + ``--set``-style
overrides + its own output folder ``<out>/runs/<id>/``). :func:`execute` runs
them as Dask futures, on a ``LocalCluster`` (``processes=True``, one thread per
worker, one worker per core by default) or on an existing scheduler:

* *resume*: a run whose folder already holds a complete, schema-valid
  ``summary.json`` made from the same inputs (scenario file, overrides and FMU
  files: :func:`~.sweep_grid.inputs_digest`) is not submitted again; its row is read back
  from disk;
* *failure is a row*: a run that fails (bad input, an FMU error part-way,
  ``complete: false``) is recorded with its error and does not stop the others;
* *worker death*: a task whose worker process dies (segfault in an FMU, killed
  by the OS) is rescheduled once, then recorded as failed with the reason
  (``KilledWorker``). For the local cluster this is the scheduler setting
  ``distributed.scheduler.allowed-failures = 1``; a Python exception that
  escapes the run (a bug, not a :class:`RailcosimError`) is retried once with
  ``retries=1``. An external scheduler applies its own ``allowed-failures``.

Nothing a worker does is needed in memory: each run writes its files
atomically (``summary.json`` last) and its record ``run.json``; the client
writes the table ``<out>/<table>.parquet`` / ``.csv`` after every finished run,
so an interrupted batch leaves a consistent table and resumes where it stopped.

The tasks of a grid sweep, their ids and input digests:
:mod:`~railcosim.orchestrator.study.sweep_grid`.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .. import interrupt
from ..errors import RailcosimError, SweepError
from ..report.files import atomic_write, write_json
from ..report.results import clear_results, write_results
from ..report.run_folder import RUN_RECORD, read_record, read_summary
from .cluster import make_client
from .side_jobs import SideJobs

#: the first columns of the sweep table (an empty table still has them)
TABLE_COLUMNS = ("run_id", "status", "error", "wall_time_s", "resumed", "attempts",
                 "worker_died")
POLL_S = 0.2  #: how often the client looks for finished runs (and for a Ctrl-C) [s]
ATTEMPTS_FILE = ".attempts"
STATUS_OK, STATUS_FAILED = "ok", "failed"

RunFn = Callable[[Any, Path], Mapping[str, Any]]


@dataclass(frozen=True)
class RunTask:
    """One run: ``load_scenario(scenario_path, overrides)`` written into ``out_dir``.

    ``params`` are the values that identify the run in the table (the varied
    keys of a sweep, empty for a paper run); all fields are plain strings so a
    task pickles to any worker.
    """

    run_id: str
    scenario_path: str
    out_dir: str
    overrides: tuple[tuple[str, str], ...] = ()
    params: tuple[tuple[str, str], ...] = ()
    inputs_digest: str = ""  #: of the scenario file, overrides and FMU files (resume check)
    #: keyword arguments of the run function beyond the scenario (a stability point's speed)
    run_args: tuple[tuple[str, str], ...] = ()
    #: Dask priority (higher first): the longest runs first keep the batch's tail short
    priority: int = 0



# ---------------------------------------------------------------------- keys and grid


@dataclass
class RunRecord:
    """A row of the sweep table (before the summary's figures are added)."""

    run_id: str
    status: str
    error: str | None = None
    wall_time_s: float | None = None
    params: dict[str, str] = field(default_factory=dict)
    resumed: bool = False
    attempts: int = 0
    worker_died: bool = False
    out_dir: str = ""
    inputs_digest: str = ""
    #: the run's defining values (SI), known even when it fails before writing a summary
    scenario: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)




# ---------------------------------------------------------------------- one run
def run_and_write(scenario: Any, out_dir: Path) -> Mapping[str, Any]:
    """The default run function: :func:`run_scenario`, then write every result file."""
    # deferred: scipy and numba (via study.scenario): loaded in the worker's task thread,
    # not while Dask unpickles the task on the worker's event loop
    from .runner import run_scenario

    clear_results(out_dir)
    result = run_scenario(scenario)
    write_results(result, out_dir, plots=True)
    return result.summary


def scenario_info(sc: Any) -> dict[str, Any]:
    """What identifies a run in a report (SI), from its Scenario."""
    return {"name": sc.name, "truck": sc.truck, "profile": sc.profile,
            "curve_radius_m": sc.track.radius_m if sc.track.layout == "curve" else None,
            "spiral_length_m": sc.track.spiral_length_m, "speed_m_s": sc.speed_m_s,
            "t_end_s": sc.t_end_s}


def _bump_attempts(out: Path) -> int:
    f = out / ATTEMPTS_FILE
    try:
        n = int(f.read_text().strip() or 0) + 1
    except (OSError, ValueError):
        n = 1
    f.write_text(f"{n}\n")
    return n


def read_attempts(out: Path) -> int:
    try:
        return int((Path(out) / ATTEMPTS_FILE).read_text().strip() or 0)
    except (OSError, ValueError):
        return 0


def execute_task(task: RunTask, run_fn: RunFn | None = None) -> dict[str, Any]:
    """Run one task on a worker; returns its record (also written as ``run.json``).

    A :class:`RailcosimError` (bad input, FMU failure) or an incomplete summary
    is a failed run, returned as a record. Any other exception escapes so that
    Dask retries the task once (``retries=1``).
    """
    from .scenario import load_scenario  # deferred: scipy and numba (as in run_and_write)

    out = Path(task.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    remove_partial_files(out)
    attempts = _bump_attempts(out)
    t0 = time.perf_counter()
    record = RunRecord(run_id=task.run_id, status=STATUS_FAILED, params=dict(task.params),
                       attempts=attempts, out_dir=str(out), inputs_digest=task.inputs_digest)
    try:
        scenario = load_scenario(task.scenario_path, dict(task.overrides))
        record.scenario = scenario_info(scenario)
        summary = (run_fn or run_and_write)(scenario, out, **dict(task.run_args))
    except RailcosimError as exc:
        record.error = f"{type(exc).__name__}: {exc}"
    else:
        if summary.get("complete"):
            record.status = STATUS_OK
        else:
            record.error = summary.get("error") or "run incomplete (no error given)"
    record.wall_time_s = time.perf_counter() - t0
    write_json(out / RUN_RECORD, record.as_dict())
    return record.as_dict()


# ---------------------------------------------------------------------- reading back
def is_complete(out: Path, digest: str = "") -> bool:
    """A finished run to keep on resume: a valid summary.json with ``complete: true``,
    made from the same inputs (``digest``, when both it and the run's record have one)."""
    s = read_summary(out)
    if not (s and s.get("complete")):
        return False
    old = (read_record(out) or {}).get("inputs_digest")
    return not (digest and old and old != digest)


def resumed_record(task: RunTask) -> dict[str, Any]:
    """The record of a run kept from an earlier invocation."""
    out = Path(task.out_dir)
    old = read_record(out) or {}
    summary = read_summary(out) or {}
    rec = RunRecord(run_id=task.run_id, status=STATUS_OK, params=dict(task.params),
                    wall_time_s=old.get("wall_time_s", summary.get("wall_time_s")),
                    resumed=True, attempts=int(old.get("attempts", 0) or 0), out_dir=str(out),
                    inputs_digest=task.inputs_digest)
    return rec.as_dict()


def flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Scalar leaves of a summary as ``a.b.c`` columns (wheelsets as ``wheelsets.1.x``)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, name + "."))
        elif isinstance(v, list):
            if v and all(isinstance(x, Mapping) for x in v):
                for i, x in enumerate(v, 1):
                    out.update(flatten(x, f"{name}.{i}."))
            else:
                out[name + ".count"] = len(v)
        else:
            out[name] = v
    return out


def table_row(record: Mapping[str, Any]) -> dict[str, Any]:
    """One table row: parameters, status, error, wall time, the summary's figures."""
    row: dict[str, Any] = {"run_id": record["run_id"]}
    row.update(record.get("params") or {})
    for k in TABLE_COLUMNS[1:]:
        row[k] = record.get(k)
    summary = read_summary(Path(record.get("out_dir", ""))) if record.get("out_dir") else None
    if summary:
        for k, v in flatten(summary).items():
            if k == "error" or k.startswith("timeseries_units."):  # units: in each run's files
                continue
            row[f"summary.{k}"] = v
    return row


def write_table(records: Iterable[Mapping[str, Any]], out_dir: Path, name: str) -> list[Path]:
    """``<name>.parquet`` and ``<name>.csv``, one row per run, written atomically."""
    import pandas as pd  # deferred: pandas (the client writes the table; workers never)

    rows = [table_row(r) for r in records]
    df = pd.DataFrame(rows) if rows else pd.DataFrame(columns=list(TABLE_COLUMNS))
    for col in df.columns:  # object columns with mixed None/str stay strings for parquet
        if df[col].dtype == object:
            df[col] = df[col].map(lambda x: None if x is None or (isinstance(x, float)
                                                                 and math.isnan(x)) else str(x))
    out = Path(out_dir)
    return [atomic_write(out / f"{name}.parquet", lambda p: df.to_parquet(p, index=False)),
            atomic_write(out / f"{name}.csv", lambda p: df.to_csv(p, index=False))]


# ---------------------------------------------------------------------- execution
def _failure_record(task: RunTask, exc: BaseException, *, worker_died: bool) -> dict:
    out = Path(task.out_dir)
    attempts = read_attempts(out)
    if worker_died:
        error = (f"worker died while running this scenario ({attempts} attempt(s); retried "
                 f"once, then given up): {type(exc).__name__}: {exc}")
    else:
        tb = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        error = f"unexpected error (retried once): {tb}"
    old = read_record(out) or {}
    wall = old.get("wall_time_s") if old.get("attempts") == attempts else None
    return RunRecord(run_id=task.run_id, status=STATUS_FAILED, error=error, wall_time_s=wall,
                     params=dict(task.params), attempts=attempts, worker_died=worker_died,
                     out_dir=str(out), inputs_digest=task.inputs_digest).as_dict()


def execute(tasks: Sequence[RunTask], out_dir: Path | str, *, table: str = "sweep",
            workers: int | None = None, scheduler: str | None = None,
            run_fn: RunFn | None = None,
            on_record: Callable[[dict, int, int], None] | None = None,
            on_start: Callable[[int], None] | None = None,
            side: SideJobs | None = None) -> list[dict]:
    """Run every task not already complete; returns the records in task order.

    ``on_start(n)`` is called once the cluster is there, with the number of runs
    submitted; ``on_record(record, done, total)`` is called as each run finishes (or is
    found complete). The table is rewritten after every finished run. ``side``: jobs
    that share the cluster with the runs (:mod:`.side_jobs`), submitted as their runs
    finish and collected before the cluster closes; with no run to do no cluster is
    started and ``side`` is left untouched (the caller does that work itself).
    """
    from distributed import as_completed  # deferred: dask/distributed
    from distributed.client import FutureCancelledError  # deferred: dask/distributed

    try:
        from distributed import KilledWorker  # deferred: dask/distributed
    except ImportError:  # pragma: no cover - older distributed
        from distributed.scheduler import KilledWorker  # deferred: dask/distributed

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ids = [t.run_id for t in tasks]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise SweepError(f"duplicate run ids: {', '.join(dup)}")
    records: dict[str, dict] = {}
    total = len(tasks)
    todo = []
    for task in tasks:
        if is_complete(Path(task.out_dir), task.inputs_digest):
            records[task.run_id] = resumed_record(task)
            if on_record:
                on_record(records[task.run_id], len(records), total)
        else:
            Path(task.out_dir).mkdir(parents=True, exist_ok=True)
            (Path(task.out_dir) / ATTEMPTS_FILE).unlink(missing_ok=True)
            todo.append(task)

    def ordered() -> list[dict]:
        return [records[t.run_id] for t in tasks if t.run_id in records]

    def finished(f: Any, task: RunTask) -> None:
        try:
            rec = f.result()
        except KilledWorker as exc:
            rec = _failure_record(task, exc, worker_died=True)
        except FutureCancelledError as exc:
            rec = _failure_record(task, exc, worker_died=False)
        except Exception as exc:  # escaped the run: recorded, others go on
            rec = _failure_record(task, exc, worker_died=False)
        if rec["status"] == STATUS_FAILED and not read_record(Path(task.out_dir)) == rec:
            write_json(Path(task.out_dir) / RUN_RECORD, rec)
        records[task.run_id] = rec
        write_table(ordered(), out, table)
        if on_record:
            on_record(rec, len(records), total)

    with interrupt.SigintGuard():  # Ctrl-C: stop waiting, keep what finished (below)
        if todo and not interrupt.requested():
            client, cluster = make_client(workers, scheduler)
            if on_start:
                on_start(len(todo))
            try:
                by_key = {}
                futures = []
                # highest priority first: the first tasks submitted start at once
                for task in sorted(todo, key=lambda t: -t.priority):
                    f = client.submit(execute_task, task, run_fn,
                                      key=f"railcosim-run-{task.run_id}-{time.time_ns()}",
                                      pure=False, retries=1, priority=task.priority)
                    by_key[f.key] = task
                    futures.append(f)
                if side is not None:
                    side.start(client, done=records)
                waiting = as_completed(futures)
                while not waiting.is_empty() and not interrupt.requested():
                    if not waiting.has_ready():
                        time.sleep(POLL_S)
                        continue
                    for f in waiting.next_batch(block=False):
                        finished(f, by_key[f.key])
                        if side is not None:
                            side.run_done(client, by_key[f.key].run_id)
                if side is not None and not interrupt.requested():
                    side.wait(client)
                if interrupt.requested():
                    client.cancel([f for f in futures if not f.done()])
                    if side is not None:
                        side.cancel(client)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
                for task in todo:  # a run stopped mid-write leaves its temporary files
                    if task.run_id not in records:
                        remove_partial_files(Path(task.out_dir))
        write_table(ordered(), out, table)
    if interrupt.requested():
        raise BatchInterrupted(len(records), total, out / f"{table}.csv")
    return ordered()


class BatchInterrupted(RailcosimError):
    """A batch stopped by Ctrl-C; the table holds the runs that finished."""

    def __init__(self, done: int, total: int, table: Path) -> None:
        super().__init__(f"interrupted with {done} of {total} run(s) finished; partial "
                         f"results in {table} (the same command resumes)")
        self.done, self.total, self.table = done, total, table


def remove_partial_files(out: Path) -> None:
    """Remove the temporary ``.*.part`` files a run stopped mid-write left in ``out``."""
    for part in Path(out).glob(".*.part"):
        part.unlink(missing_ok=True)


def summarize_records(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Counts for the closing line: ok, failed, resumed, worker deaths, run wall time."""
    return {
        "total": len(records),
        "ok": sum(r["status"] == STATUS_OK for r in records),
        "failed": sum(r["status"] != STATUS_OK for r in records),
        "resumed": sum(bool(r.get("resumed")) for r in records),
        "worker_died": [r["run_id"] for r in records if r.get("worker_died")],
        "run_wall_time_s": sum(float(r.get("wall_time_s") or 0.0) for r in records),
    }
