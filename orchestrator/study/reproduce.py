"""Reproduce the paper: every scenario of ``scenarios/paper/`` as one batch, then the report.

:func:`reproduce` loads (validates) every selected scenario, runs them through
:func:`~railcosim.orchestrator.study.sweep.execute` (Dask: parallel, resumable,
failures recorded), writes ``<out>/runs.parquet``/``.csv``, ``<out>/reproduce.json``
(wall time, cluster), the six vehicles' linear stability (:func:`write_stability`)
and the report (:mod:`~railcosim.orchestrator.report.document`). Run ids are the
scenario file stems.
"""

from __future__ import annotations

import fnmatch
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ScenarioError, SweepError
from .cluster import default_workers
from .locations import paper_dir
from .sweep import RunFn, RunTask, execute
from .sweep_grid import inputs_digest

TABLE = "runs"
#: the vehicles of the report's stability section (:func:`write_stability`)
STABILITY_VEHICLES = ("conventional_new_aar", "self_steered_new_aar",
                      "forced_steered_new_aar", "conventional_heumann",
                      "self_steered_heumann", "forced_steered_heumann")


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
    """One task per scenario file; every file is loaded first (all problems at once)."""
    from .scenario import load_scenario

    problems = []
    for f in files:
        try:
            load_scenario(f)
        except ScenarioError as exc:
            problems.append(str(exc))
    if problems:
        raise SweepError("paper scenarios do not load (nothing was run):\n"
                         + "\n".join(problems))
    return [RunTask(run_id=f.stem, scenario_path=str(f.resolve()),
                    out_dir=str(Path(out_dir).resolve() / "runs" / f.stem),
                    inputs_digest=inputs_digest(f.resolve(), {})) for f in files]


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
    from ..report.document import write_report

    out = Path(out_dir)
    files = select(scenario_dir or paper_dir(), only)
    tasks = tasks_for(files, out)
    cluster = (f"scheduler {scheduler}" if scheduler else
               f"LocalCluster, {workers or default_workers()} worker process(es)")
    t0 = time.perf_counter()
    records = execute(tasks, out, table=TABLE, workers=workers, scheduler=scheduler,
                      run_fn=run_fn, on_record=on_record, on_start=on_start)
    elapsed = time.perf_counter() - t0
    meta: dict[str, Any] = {"elapsed_s": elapsed, "cluster": cluster,
                            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                            "runs": [r["run_id"] for r in records],
                            "kept": [r["run_id"] for r in records if r.get("resumed")]}
    from ..report.files import write_json

    write_json(out / "reproduce.json", meta)
    if run_fn is None:  # the real model: the six vehicles' linear stability (docs/model.md §5)
        write_stability(out)
    md, page = write_report(out, meta=meta)
    return Reproduction(records, md, page, elapsed, cluster)


def read_meta(out_dir: Path) -> dict:
    try:
        return json.loads((Path(out_dir) / "reproduce.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def write_stability(out_dir: Path, n_speeds: int = 24, fmu_dir: Path | None = None) -> Path:
    """Critical speed, frequency and mode of each paper vehicle; ``OUT/stability_vehicles.json``
    (``fmu_dir``: the built FMUs, default build/fmus; only their parameter names are read)."""
    from ..report.stability_section import FILE, READING
    from .scenario import load_scenario
    from .stability_run import parse_speed_range, run_stability, speed_grid

    wall = time.perf_counter()
    grid = speed_grid(*parse_speed_range("20..250 mph"), n_speeds)
    vehicles: dict[str, Any] = {}
    for name in STABILITY_VEHICLES:
        try:
            run = run_stability(load_scenario(paper_dir() / f"{name}.toml"), grid,
                                readings=(READING,), fmu_dir=fmu_dir)
        except Exception as exc:  # the section states the failure; the report still builds
            vehicles[name] = {"error": f"{type(exc).__name__}: {exc}"}
            continue
        sc = run.scans[READING]
        m = sc.critical_mode
        vehicles[name] = {"critical_speed_m_s": sc.critical_speed,
                          "frequency_Hz": None if m is None else m.frequency_Hz,
                          "mode": None if m is None else m.label(3),
                          "unstable_at_every_speed": sc.unstable_everywhere}
    data = {"reading": READING, "speeds_m_s": [float(grid[0]), float(grid[-1])],
            "n_speeds": n_speeds, "creep": "linear", "track": "tangent",
            "wall_time_s": time.perf_counter() - wall, "vehicles": vehicles}
    path = Path(out_dir) / FILE
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    return path
