"""Parameter sweeps and batches of runs on Dask distributed, resumable and fault tolerant.

A batch is a list of :class:`RunTask` (scenario file + ``--set``-style
overrides + its own output folder ``<out>/runs/<id>/``). :func:`execute` runs
them as Dask futures, on a ``LocalCluster`` (``processes=True``, one thread per
worker, one worker per core by default) or on an existing scheduler:

* *resume*: a run whose folder already holds a complete, schema-valid
  ``summary.json`` made from the same inputs (scenario file, overrides and FMU
  files: :func:`inputs_digest`) is not submitted again; its row is read back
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

:func:`build_grid` turns ``--vary key=v1,v2`` options into tasks, validating
every key and value (unknown key with the nearest valid one, empty range,
repeated value, value rejected by the scenario schema) before anything runs.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
import re
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .. import interrupt
from ..errors import RailcosimError, ScenarioError, SweepError
from .cluster import make_client
from .side_jobs import SideJobs

#: Shorthands accepted by ``--vary`` besides ``section.key`` and unique bare keys.
KEY_ALIASES = {
    "spiral_length": "track.spiral",
    "exit_spiral_length": "track.exit_spiral",
    "tangent_length": "track.tangent",
    "curvature": "track.degrees",
    "curve_degrees": "track.degrees",
    "curve_radius": "track.radius",
    "mu": "contact.friction",
}
RUN_RECORD = "run.json"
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


# ---------------------------------------------------------------------- keys and grid
def valid_keys() -> list[str]:
    """Every ``section.key`` a scenario accepts (the ``--set`` keys)."""
    from .scenario import SCHEMA

    return [f"{s}.{k}" for s, keys in SCHEMA.items() for k in keys]


def resolve_key(key: str) -> tuple[str | None, str | None]:
    """``(dotted key, None)`` or ``(None, problem with the nearest valid key)``."""
    key = key.strip()
    keys = valid_keys()
    if key in keys:
        return key, None
    if key in KEY_ALIASES:
        return KEY_ALIASES[key], None
    if re.fullmatch(r"fmu\.(track|wheelrail|vehicle)\.parameters\.[A-Za-z_][\w\[\]]*", key):
        return key, None  # an FMU parameter: its value is checked by the FMU at setup
    bare = [k for k in keys if k.split(".", 1)[1] == key]
    if len(bare) == 1:
        return bare[0], None
    if not key:
        return None, "empty key"
    candidates = keys + list(KEY_ALIASES)
    near = difflib.get_close_matches(key, candidates, n=1, cutoff=0.5)
    if not near:
        near = difflib.get_close_matches(key, [k.split(".", 1)[1] for k in keys], n=1,
                                         cutoff=0.5)
        near = [next(k for k in keys if k.endswith("." + near[0]))] if near else []
    hint = f"; did you mean {near[0]!r}?" if near else ""
    return None, (f"unknown key {key!r}{hint} (valid: section.key as for --set, e.g. "
                  f"track.spiral, vehicle.speed, contact.friction; "
                  f"or fmu.<role>.parameters.<name>)")


def parse_vary(items: Sequence[str]) -> list[tuple[str, list[str]]]:
    """``["track.spiral=25ft,50ft"]`` -> ``[("track.spiral", ["25ft", "50ft"])]``.

    Raises :class:`SweepError` listing every problem (missing ``=``, unknown key,
    empty range or value, repeated value or key).
    """
    problems: list[str] = []
    out: list[tuple[str, list[str]]] = []
    seen: dict[str, str] = {}
    if not items:
        raise SweepError("no --vary given: a sweep needs at least one --vary key=v1,v2,...")
    for item in items:
        if "=" not in item:
            problems.append(f"--vary {item!r}: expected key=v1,v2,... "
                            "(e.g. --vary track.spiral=25ft,50ft)")
            continue
        key, err = resolve_key(item.split("=", 1)[0])
        if err:
            problems.append(f"--vary {item!r}: {err}")
            continue
        values, err = axis_values(item, key, seen)
        if err:
            problems.append(err)
            continue
        out.append((key, values))
    if problems:
        raise SweepError(f"{len(problems)} problem(s) in the sweep definition:\n  - "
                         + "\n  - ".join(problems))
    return out


def axis_values(item: str, key: str, seen: dict[str, str]) -> tuple[list[str], str | None]:
    """The values of ``--vary key=v1,v2,...`` or ``([], problem)``: an empty range or
    value, a range ``a..b`` instead of a list, a repeated value, a ``key`` already in
    ``seen`` (resolved key -> its item; the item is added)."""
    raw_key, text = item.split("=", 1)
    values = [v.strip() for v in text.split(",")]
    if not any(values):
        return [], (f"--vary {item!r}: empty range (give at least one value, "
                    f"e.g. {raw_key.strip()}=v1,v2)")
    if not all(values):
        return [], f"--vary {item!r}: empty value in the list {text!r}"
    ranged = [v for v in values if ".." in v]
    if ranged:
        return [], (f"--vary {item!r}: {ranged[0]!r} is not a value (a sweep takes "
                    f"a list, not a range): list the values, e.g. "
                    f"{raw_key.strip()}=50ft,100ft,150ft")
    dup = sorted({v for v in values if values.count(v) > 1})
    if dup:
        return [], f"--vary {item!r}: repeated value(s) {', '.join(dup)}"
    if key in seen:
        return [], f"--vary {item!r}: key {key} already varied by --vary {seen[key]!r}"
    seen[key] = item
    return values, None


def _slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9.+-]+", "", text.replace(" ", ""))
    return s[:24] or "v"


def run_id(params: Mapping[str, str]) -> str:
    """Deterministic, readable id of a parameter point: ``spiral=25ft-1a2b3c4d``."""
    canon = json.dumps(sorted(params.items()), separators=(",", ":"))
    digest = hashlib.sha1(canon.encode("utf-8")).hexdigest()[:8]
    readable = "_".join(f"{k.rsplit('.', 1)[-1]}={_slug(v)}" for k, v in params.items())
    return f"{readable[:80]}-{digest}" if readable else digest


def inputs_digest(scenario_path: Path | str, overrides: Mapping[str, str]) -> str:
    """SHA-1 over what a run depends on: scenario file, overrides, the FMU files it uses.

    A kept result whose digest differs (scenario edited, FMUs rebuilt) is run again.
    """
    from ..engine.system import DEFAULT_FMU_FILES
    from .locations import default_fmu_dir
    from .scenario import load_scenario

    h = hashlib.sha1()
    path = Path(scenario_path)
    h.update(path.read_bytes())
    h.update(json.dumps(sorted(overrides.items())).encode("utf-8"))
    sc = load_scenario(path, dict(overrides))
    base = default_fmu_dir()
    for role in sorted(DEFAULT_FMU_FILES):
        fmu = Path(sc.fmu_paths.get(role, base / DEFAULT_FMU_FILES[role]))
        h.update(role.encode("utf-8"))
        try:
            h.update(hashlib.sha1(fmu.read_bytes()).digest())
        except OSError:
            h.update(b"missing")
    return h.hexdigest()


def build_grid(scenario: Path | str, vary: Sequence[str], out_dir: Path | str,
               sets: Mapping[str, str] | None = None) -> list[RunTask]:
    """The tasks of a grid sweep, every key and value validated first.

    Each value is checked alone against the scenario (so the message names the
    ``--vary`` item), then every grid point is loaded; all problems are raised
    together as one :class:`SweepError` before anything runs.
    """
    from .scenario import load_scenario

    path = Path(scenario).resolve()
    sets = dict(sets or {})
    try:
        load_scenario(path, sets)
    except ScenarioError as exc:
        raise SweepError(f"the base scenario does not load: {exc}") from exc
    axes = parse_vary(vary)
    problems: list[str] = []
    for key, values in axes:
        for v in values:
            try:
                load_scenario(path, {**sets, key: v})
            except ScenarioError as exc:
                lines = [ln.strip(" -") for ln in str(exc).splitlines()[1:]] or [str(exc)]
                problems.extend(f"--vary {key}={v}: {ln}" for ln in lines)
    if problems:
        raise SweepError(f"{len(problems)} problem(s) in the sweep values (nothing was run):"
                         "\n  - " + "\n  - ".join(problems))
    tasks = []
    keys = [k for k, _ in axes]
    for combo in itertools.product(*(vals for _, vals in axes)):
        params = dict(zip(keys, combo, strict=True))
        try:
            load_scenario(path, {**sets, **params})
        except ScenarioError as exc:
            problems.append(f"grid point {params}: {exc}")
            continue
        rid = run_id(params)
        overrides = {**sets, **params}
        tasks.append(RunTask(run_id=rid, scenario_path=str(path),
                             out_dir=str(Path(out_dir).resolve() / "runs" / rid),
                             overrides=tuple(overrides.items()),
                             params=tuple(params.items()),
                             inputs_digest=inputs_digest(path, overrides)))
    if problems:
        raise SweepError(f"{len(problems)} grid point(s) are invalid (nothing was run):\n  - "
                         + "\n  - ".join(problems))
    return tasks


# ---------------------------------------------------------------------- one run
def run_and_write(scenario: Any, out_dir: Path) -> Mapping[str, Any]:
    """The default run function: :func:`run_scenario`, then write every result file."""
    from ..report.results import clear_results, write_results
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
    from ..report.files import write_json
    from .scenario import load_scenario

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
def read_summary(out: Path) -> dict | None:
    """The run's summary.json if it exists and is schema-valid, else None."""
    from ..report.results import validate_summary

    p = Path(out) / "summary.json"
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and not validate_summary(data) else None


def is_complete(out: Path, digest: str = "") -> bool:
    """A finished run to keep on resume: a valid summary.json with ``complete: true``,
    made from the same inputs (``digest``, when both it and the run's record have one)."""
    s = read_summary(out)
    if not (s and s.get("complete")):
        return False
    old = (read_record(out) or {}).get("inputs_digest")
    return not (digest and old and old != digest)


def read_record(out: Path) -> dict | None:
    try:
        data = json.loads((Path(out) / RUN_RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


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
    import pandas as pd

    from ..report.files import atomic_write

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
    from distributed import as_completed
    from distributed.client import FutureCancelledError

    try:
        from distributed import KilledWorker
    except ImportError:  # pragma: no cover - older distributed
        from distributed.scheduler import KilledWorker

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
            from ..report.files import write_json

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
