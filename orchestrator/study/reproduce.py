"""Reproduce the paper: every scenario of ``scenarios/paper/`` as one batch, then the report.

:func:`reproduce` loads (validates) every selected scenario, runs them through
:func:`~railcosim.orchestrator.study.sweep.execute` (Dask: parallel, resumable,
failures recorded), writes ``<out>/runs.parquet``/``.csv``, ``<out>/reproduce.json``
(wall time, cluster), the six vehicles' linear stability (:func:`write_stability`)
and the report (:mod:`~railcosim.orchestrator.report.document`). Run ids are the
scenario file stems.

The stability of each vehicle and the report's most expensive figures (the wear
and comparison panels) are jobs on the batch's cluster (:func:`side_jobs_for`,
:mod:`.side_jobs`): they run on the cores the runs leave idle, a figure as soon as
its runs are done, and the report only assembles them. A job that fails or was
not run (every run kept from an earlier invocation: no cluster) is done in the
client as before, with the same functions, so the files are the same either way.
"""

from __future__ import annotations

import fnmatch
import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ScenarioError, SweepError
from ..report import paper_targets as pt
from ..report.document import write_report
from ..report.figures import draw_comparison_panel
from ..report.files import write_json
from ..report.stability_section import FILE, READING
from ..report.wear_section import draw_wear_panel
from .cluster import default_workers
from .locations import paper_dir
from .side_jobs import SideJob, SideJobs
from .sweep import RunFn, RunTask, execute, remove_partial_files
from .sweep_grid import inputs_digest

TABLE = "runs"
#: the vehicles of the report's stability section (:func:`write_stability`)
STABILITY_VEHICLES = ("conventional_new_aar", "self_steered_new_aar",
                      "forced_steered_new_aar", "conventional_heumann",
                      "self_steered_heumann", "forced_steered_heumann")
STABILITY_SPEEDS = "20..250 mph"  #: the speed range of :func:`write_stability`


def select(scenario_dir: Path, only: Sequence[str] | None = None) -> list[Path]:
    """The scenario files, filtered by glob patterns on the stem (comma-separated allowed)."""
    files = sorted(Path(scenario_dir).glob("*.toml"))
    if not files:
        raise SweepError(f"{scenario_dir}: no scenario files (*.toml)")
    pats = [p.strip() for item in (only or []) for p in item.split(",") if p.strip()]
    if only is not None and not pats and only:
        raise SweepError("--only: empty pattern")
    if pats:
        chosen = [f for f in files if any(fnmatch.fnmatchcase(f.stem, p) for p in pats)]
        if not chosen:
            raise SweepError(f"--only {','.join(pats)}: matches none of "
                             f"{', '.join(f.stem for f in files)}")
        return chosen
    return files


def tasks_for(files: Sequence[Path], out_dir: Path) -> list[RunTask]:
    """One task per scenario file; every file is loaded first (all problems at once).

    The longer a run's simulated time, the higher its priority (:func:`run_priority`):
    the longest runs start first and the short ones fill the batch's tail.
    """
    from .scenario import load_scenario  # deferred: scipy, numba (study.scenario)

    problems = []
    t_end = {}
    for f in files:
        try:
            t_end[f] = load_scenario(f).t_end_s
        except ScenarioError as exc:
            problems.append(str(exc))
    if problems:
        raise SweepError("paper scenarios do not load (nothing was run):\n"
                         + "\n".join(problems))
    return [RunTask(run_id=f.stem, scenario_path=str(f.resolve()),
                    out_dir=str(Path(out_dir).resolve() / "runs" / f.stem),
                    inputs_digest=inputs_digest(f.resolve(), {}),
                    priority=run_priority(t_end[f])) for f in files]


def run_priority(t_end_s: float) -> int:
    """Dask priority of a run: its simulated time in ms (its cost grows with it), above
    the stability jobs (:data:`STABILITY_PRIORITY`), below the figures."""
    return int(round(1000.0 * t_end_s)) + 1


#: the six vehicles' stability after every run (shorter than a run: they fill the tail)
STABILITY_PRIORITY = 0
#: a figure as soon as its runs are there (short; the run's files are fresh)
FIGURE_PRIORITY = 10**9


def side_jobs_for(tasks: Sequence[RunTask], out_dir: Path, *,
                  stability: bool = True) -> SideJobs:
    """The jobs sharing the batch's cluster: each paper vehicle's linear stability
    (:func:`stability_entry`), each main run's wear panel once it is done and each
    profile's comparison panel once its three runs are (the report's most expensive
    figures, drawn by the same functions the report calls)."""
    out = Path(out_dir).resolve()
    ids = {t.run_id for t in tasks}
    jobs = [SideJob(f"stability-{name}", stability_entry, (name,),
                    priority=STABILITY_PRIORITY) for name in STABILITY_VEHICLES if stability]
    for profile in pt.PROFILES:
        main = [f"{t}_{profile}" for t in pt.TRUCKS if f"{t}_{profile}" in ids]
        jobs += [SideJob(f"wear-{rid}", draw_wear_panel, (out, rid), frozenset({rid}),
                         FIGURE_PRIORITY) for rid in main]
        if main:
            jobs.append(SideJob(f"comparison-{profile}", draw_comparison_panel, (out, profile),
                                frozenset(main), FIGURE_PRIORITY))
    return SideJobs(jobs)


@dataclass
class Reproduction:
    records: list[dict]
    report_md: Path
    report_html: Path
    elapsed_s: float
    cluster: str


def reproduce(out_dir: Path, *, workers: int | None = None, scheduler: str | None = None,
              only: Sequence[str] | None = None, scenario_dir: Path | None = None,
              run_fn: RunFn | None = None,
              on_record: Callable[[dict, int, int], None] | None = None,
              on_start: Callable[[int], None] | None = None) -> Reproduction:
    """Run the paper's scenarios (those not already complete) and write the report."""
    out = Path(out_dir)
    files = select(scenario_dir or paper_dir(), only)
    tasks = tasks_for(files, out)
    cluster = (f"scheduler {scheduler}" if scheduler else
               f"LocalCluster, {workers or default_workers()} worker process(es)")
    t0 = time.perf_counter()
    side = side_jobs_for(tasks, out, stability=run_fn is None)
    try:
        records = execute(tasks, out, table=TABLE, workers=workers, scheduler=scheduler,
                          run_fn=run_fn, on_record=on_record, on_start=on_start, side=side)
    finally:  # a figure job stopped mid-write (Ctrl-C) leaves its temporary file
        remove_partial_files(out / "figures")
    elapsed = time.perf_counter() - t0
    meta: dict[str, Any] = {"elapsed_s": elapsed, "cluster": cluster,
                            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                            "runs": [r["run_id"] for r in records],
                            "kept": [r["run_id"] for r in records if r.get("resumed")]}
    write_json(out / "reproduce.json", meta)
    if run_fn is None:  # the real model: the six vehicles' linear stability (docs/model.md §5)
        write_stability(out, entries={k.removeprefix("stability-"): v
                                      for k, v in side.results.items()
                                      if k.startswith("stability-")})
    drawn = [Path(v) for k, v in side.results.items()
             if not k.startswith("stability-") and v is not None]
    md, page = write_report(out, meta=meta, drawn=drawn)
    return Reproduction(records, md, page, elapsed, cluster)


def read_meta(out_dir: Path) -> dict:
    try:
        return json.loads((Path(out_dir) / "reproduce.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def stability_entry(name: str, n_speeds: int = 24, fmu_dir: Path | None = None) -> dict:
    """Critical speed, frequency and mode of paper vehicle ``name`` (its scenario file's
    stem), or ``{"error": ...}``; ``wall_time_s`` its computing time."""
    # deferred: scipy, numba (study.scenario, study.stability_run): a Dask worker
    # unpickling a side job imports this module; they load only when the job runs
    from .scenario import load_scenario
    from .stability_run import parse_speed_range, run_stability, speed_grid  # deferred: as above

    wall = time.perf_counter()
    grid = speed_grid(*parse_speed_range(STABILITY_SPEEDS), n_speeds)
    try:
        run = run_stability(load_scenario(paper_dir() / f"{name}.toml"), grid,
                            readings=(READING,), fmu_dir=fmu_dir)
    except Exception as exc:  # the section states the failure; the report still builds
        return {"error": f"{type(exc).__name__}: {exc}",
                "wall_time_s": time.perf_counter() - wall}
    sc = run.scans[READING]
    m = sc.critical_mode
    return {"critical_speed_m_s": sc.critical_speed,
            "frequency_Hz": None if m is None else m.frequency_Hz,
            "mode": None if m is None else m.label(3),
            "unstable_at_every_speed": sc.unstable_everywhere,
            "wall_time_s": time.perf_counter() - wall}


def write_stability(out_dir: Path, n_speeds: int = 24, fmu_dir: Path | None = None,
                    entries: Mapping[str, dict] | None = None) -> Path:
    """Critical speed, frequency and mode of each paper vehicle; ``OUT/stability_vehicles.json``
    (``fmu_dir``: the built FMUs, default build/fmus; only their parameter names are read).

    ``entries``: vehicles already analysed (on the batch's cluster, :func:`side_jobs_for`,
    same ``n_speeds`` and FMUs); the others are analysed here. ``wall_time_s`` is the sum
    of the vehicles' computing times.
    """
    from .stability_run import parse_speed_range, speed_grid  # deferred: as in stability_entry

    grid = speed_grid(*parse_speed_range(STABILITY_SPEEDS), n_speeds)
    done = dict(entries or {})
    vehicles: dict[str, Any] = {name: done.get(name) or stability_entry(name, n_speeds, fmu_dir)
                                for name in STABILITY_VEHICLES}
    data = {"reading": READING, "speeds_m_s": [float(grid[0]), float(grid[-1])],
            "n_speeds": n_speeds, "creep": "linear", "track": "tangent",
            "wall_time_s": sum(float(v.get("wall_time_s") or 0.0) for v in vehicles.values()),
            "vehicles": vehicles}
    path = Path(out_dir) / FILE
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return path
