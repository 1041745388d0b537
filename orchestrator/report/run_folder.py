"""What a run folder holds, read back: ``summary.json`` (when schema-valid) and the
run's record ``run.json`` (written by :func:`~railcosim.orchestrator.study.sweep.execute_task`).

Read by the batch (resume) and by the report (scoring); neither needs the other.
"""

from __future__ import annotations

import json
from pathlib import Path

from .results import validate_summary

RUN_RECORD = "run.json"


def read_summary(out: Path) -> dict | None:
    """The run's summary.json if it exists and is schema-valid, else None."""
    p = Path(out) / "summary.json"
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and not validate_summary(data) else None


def read_record(out: Path) -> dict | None:
    try:
        data = json.loads((Path(out) / RUN_RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None
