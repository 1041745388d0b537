"""Reproduce the paper: every scenario of ``scenarios/paper/`` as one batch, then the report.

:func:`reproduce` loads (validates) every selected scenario, runs them through
:func:`~railcosim.orchestrator.sweep.execute` (Dask: parallel, resumable,
failures recorded), writes ``<out>/runs.parquet``/``.csv``, ``<out>/reproduce.json``
(wall time, cluster) and the report (:mod:`~railcosim.orchestrator.report`).
Run ids are the scenario file stems.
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
from .sweep import RunFn, RunTask, default_workers, execute, inputs_digest

PAPER_DIR = Path("scenarios") / "paper"
TABLE = "runs"


def paper_dir() -> Path:
    """``scenarios/paper`` of the working directory if it has one, else of the source tree."""
    from .runner import REPO_ROOT

    return PAPER_DIR if PAPER_DIR.is_dir() else REPO_ROOT / PAPER_DIR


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
              on_record: Callable[[dict, int, int], None] | None = None) -> Reproduction:
    """Run the paper's scenarios (those not already complete) and write the report."""
    from ..report.scoring import write_report

    out = Path(out_dir)
    files = select(scenario_dir or paper_dir(), only)
    tasks = tasks_for(files, out)
    cluster = (f"scheduler {scheduler}" if scheduler else
               f"LocalCluster, {workers or default_workers()} worker process(es)")
    t0 = time.perf_counter()
    records = execute(tasks, out, table=TABLE, workers=workers, scheduler=scheduler,
                      run_fn=run_fn, on_record=on_record)
    elapsed = time.perf_counter() - t0
    meta: dict[str, Any] = {"elapsed_s": elapsed, "cluster": cluster,
                            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                            "runs": [r["run_id"] for r in records],
                            "kept": [r["run_id"] for r in records if r.get("resumed")]}
    from ..report.results import write_json

    write_json(out / "reproduce.json", meta)
    if run_fn is None:  # the real model: the six vehicles' linear stability (model.md §5)
        from ..report.stability_section import write_stability

        write_stability(out)
    md, page = write_report(out, meta=meta)
    return Reproduction(records, md, page, elapsed, cluster)


def read_meta(out_dir: Path) -> dict:
    try:
        return json.loads((Path(out_dir) / "reproduce.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
