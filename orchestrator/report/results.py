"""Run results: the summary's figures of merit and atomic writing of every file.

Files written by :func:`write_results` into the output folder, each first under
a temporary name and then moved into place with ``os.replace`` (a failed run
never leaves a half-written file under a final name); ``summary.json`` is
written last:

``timeseries.parquet``
    every recorded FMU output (columns ``role.row[i]``), the contact modes and the
    per-patch wear and RCF columns ``wear.<kind>_<patch>[i]`` (:mod:`.wear_results`),
    SI, time column ``t_s`` (and ``h_s``, the step that ended at ``t_s``); each
    field's metadata holds ``unit`` and ``description`` (the FMU's own), and the
    schema's ``PANDAS_ATTRS`` the same as ``{"units": ..., "descriptions": ...}``, so
    ``pyarrow.parquet.read_schema(f).field(c).metadata`` and
    ``pandas.read_parquet(f).attrs["units"]`` both give them;
``events.json``
    every contact-mode change and rejected step;
``*.png``
    the plots of :mod:`~railcosim.orchestrator.report.plots`;
``summary.json``
    the keys of ``summary.schema.json`` (:func:`validate_summary`; the ``wear`` block:
    :mod:`.wear_results`), with
    ``complete: false``, ``error`` and ``t_reached_s`` when the run stopped early,
    and ``timeseries_units`` (column -> unit).

Every file gets the permissions the user's umask allows (as ``open`` would
create it), not the owner-only mode of a temporary file.

Definitions (SI): *steady* is the time-weighted mean over the last 0.5 s of the
run; *peak* the largest absolute value over the run; the *drift* of a steady
value, its change from the mean over the 0.5 s before, relative: it says whether
the run ended settled. The *leading outer wheel*
is wheelset 1's wheel on the outer rail: the right wheel in a left-hand curve,
the left wheel in a right-hand one. Its *lateral force* is the total lateral
force between the wheel and its rail (WheelRail ``Y_R``/``Y_L``: rail on wheel,
positive toward the track centre; else ``F_rail``, sign flipped to the same
sense), so a flanging force comes out positive. *Work* is the contact work (creep force .
creepage) summed over a wheel's contact patches, then over the four wheels of
the front truck and over all eight wheels of the vehicle. Peaks of single
wheels (lateral force, leading-outer-wheel work) come from the recorder's
every-step tracking; the truck and vehicle work peaks from the recorded
(possibly decimated) samples.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from railcosim.fmus.common.stations import N_WHEELSETS

from .columns import lateral_force_column, outer_side, work_columns
from .files import atomic_write, write_json
from .plots import plot_all
from .wear_results import scenario_coefficients, wear_columns, wear_summary

SCHEMA_PATH = Path(__file__).resolve().parent / "summary.schema.json"
STEADY_WINDOW_S = 0.5

@dataclass
class Result:
    """What :func:`~railcosim.orchestrator.study.runner.run_scenario` returns."""

    scenario: Any
    columns: Mapping[str, np.ndarray]
    stats: Any
    peaks: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    complete: bool = True
    error: str | None = None
    summary: dict = field(default_factory=dict)
    #: the run stopped early because of a Ctrl-C (:mod:`~railcosim.orchestrator.interrupt`)
    interrupted: bool = False
    #: column -> (unit, description) (:mod:`..cosim.column_units`); written into the Parquet
    #: schema and the summary's ``timeseries_units``
    column_info: Mapping[str, tuple[str, str]] = field(default_factory=dict)

    def write(self, out_dir: Path, *, plots: bool = True) -> list[Path]:
        return write_results(self, out_dir, plots=plots)


# ---------------------------------------------------------------------- helpers
def steady_mean(t: np.ndarray, y: np.ndarray, window: float = STEADY_WINDOW_S) -> float | None:
    """Time-weighted (trapezoidal) mean of ``y`` over the last ``window`` seconds."""
    if t.size == 0:
        return None
    t1 = float(t[-1])
    t0 = t1 - window
    mask = t >= t0
    tt, yy = t[mask], y[mask]
    if tt.size < 2 or tt[-1] - tt[0] <= 0.0:
        return float(yy[-1]) if yy.size else None
    return float(np.trapezoid(yy, tt) / (tt[-1] - tt[0]))


def steady_drift(t: np.ndarray, y: np.ndarray, window: float = STEADY_WINDOW_S) -> float | None:
    """How far from steady the run ended: the steady mean minus the mean over the
    window before it, relative to the steady mean (None if the run is too short or
    the mean is 0). A settled run gives a few 1e-4 or less."""
    if t.size < 2 or float(t[-1] - t[0]) < 2.0 * window:
        return None
    last = steady_mean(t, y, window)
    before_mask = t <= float(t[-1]) - window
    prev = steady_mean(t[before_mask], y[before_mask], window)
    if last is None or prev is None or last == 0.0:
        return None
    return float((last - prev) / abs(last))


def peak_abs(t: np.ndarray, y: np.ndarray) -> tuple[float | None, float | None]:
    if y.size == 0:
        return None, None
    k = int(np.argmax(np.abs(y)))
    return float(abs(y[k])), float(t[k])


def _num(x: Any) -> float | None:
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def two_point_intervals(mode_changes: Sequence[Any], initial_modes: Sequence[int],
                        t_start: float, t_stop: float) -> list[list[list[float]]]:
    """Per wheelset, the ``[start, end]`` intervals with a non-zero contact mode."""
    out: list[list[list[float]]] = [[] for _ in range(N_WHEELSETS)]
    open_at: list[float | None] = [t_start if (i < len(initial_modes) and initial_modes[i])
                                   else None for i in range(N_WHEELSETS)]
    for mc in mode_changes:
        i = mc.wheelset - 1
        if i >= N_WHEELSETS:
            continue
        if mc.old == 0 and mc.new != 0:
            open_at[i] = mc.t_s
        elif mc.old != 0 and mc.new == 0 and open_at[i] is not None:
            out[i].append([open_at[i], mc.t_s])
            open_at[i] = None
    for i in range(N_WHEELSETS):
        if open_at[i] is not None:
            out[i].append([open_at[i], t_stop])
    return out


def summarize(result: Result) -> dict:
    """The summary.json content (keys of ``summary.schema.json``)."""
    sc, cols, stats = result.scenario, result.columns, result.stats
    t = np.asarray(cols.get("t_s", np.zeros(0)))
    side = outer_side(sc.track.hand)
    lat_name, sign = lateral_force_column(cols, side)
    lat = np.asarray(cols.get(lat_name, np.zeros(0)) if lat_name else np.zeros(0), dtype=float)
    lat_steady = steady_mean(t, sign * lat) if lat.size else None
    if lat_name in result.peaks:
        lat_peak, lat_peak_t = result.peaks[lat_name]
    else:
        lat_peak, lat_peak_t = peak_abs(t, lat) if lat.size else (None, None)

    def wheel_work(s: str, ws: int) -> np.ndarray | None:
        names = work_columns(cols, s, ws)
        if names is None:
            return None
        return np.sum([np.asarray(cols[n], dtype=float) for n in names], axis=0)

    lead = wheel_work(side, 1)
    truck_parts = [wheel_work(s, ws) for ws in (1, 2) for s in ("L", "R")]
    all_parts = [wheel_work(s, ws) for ws in range(1, N_WHEELSETS + 1) for s in ("L", "R")]
    truck = None if any(p is None for p in truck_parts) else np.sum(truck_parts, axis=0)
    vehicle = None if any(p is None for p in all_parts) else np.sum(all_parts, axis=0)

    def steady(y: np.ndarray | None) -> float | None:
        return None if y is None or t.size == 0 else _num(steady_mean(t, y))

    def peak(y: np.ndarray | None) -> float | None:
        return None if y is None or t.size == 0 else _num(peak_abs(t, y)[0])

    lead_names = work_columns(cols, side, 1)
    lead_peak = peak(lead)
    if lead_names and len(lead_names) == 1 and lead_names[0] in result.peaks:
        lead_peak = _num(result.peaks[lead_names[0]][0])  # every step, not decimated

    initial = []
    for i in range(1, N_WHEELSETS + 1):
        c = cols.get(f"wheelrail.mode[{i}]")
        initial.append(int(c[0]) if c is not None and len(c) else 0)
    t_start = float(t[0]) if t.size else 0.0
    t_stop = float(t[-1]) if t.size else t_start
    intervals = two_point_intervals(stats.mode_changes, initial, t_start, t_stop)
    wheelsets = []
    for i in range(1, N_WHEELSETS + 1):
        y = cols.get(f"vehicle.y_ws[{i}]")
        psi = cols.get(f"vehicle.psi_ws[{i}]")
        y = np.asarray(y, dtype=float) if y is not None else None
        psi = np.asarray(psi, dtype=float) if psi is not None else None
        wheelsets.append({
            "first_two_point_time_s": intervals[i - 1][0][0] if intervals[i - 1] else None,
            "two_point_intervals_s": intervals[i - 1],
            "max_abs_lateral_m": peak(y),
            "steady_lateral_m": steady(y),
            "max_abs_aoa_rad": peak(psi),
            "steady_aoa_rad": steady(psi),
        })
    return {
        "scenario": sc.name,
        "truck": sc.truck,
        "profile": sc.profile,
        "curve_radius_m": _num(sc.track.radius_m) if sc.track.layout == "curve" else None,
        "spiral_length_m": float(sc.track.spiral_length_m),
        "speed_m_s": float(sc.speed_m_s),
        "t_end_s": float(sc.t_end_s),
        "leading_outer_wheel": {
            "lateral_force_steady_N": _num(lat_steady),
            "lateral_force_peak_N": _num(lat_peak),
            "lateral_force_peak_time_s": _num(lat_peak_t),
            "work_steady_J_per_m": steady(lead),
            "work_peak_J_per_m": lead_peak,
            "lateral_force_steady_drift": (_num(steady_drift(t, sign * lat))
                                           if lat.size else None),
            "work_steady_drift": None if lead is None else _num(steady_drift(t, lead)),
        },
        "front_truck_work_steady_J_per_m": steady(truck),
        "front_truck_work_peak_J_per_m": peak(truck),
        "vehicle_work_steady_J_per_m": steady(vehicle),
        "vehicle_work_peak_J_per_m": peak(vehicle),
        "wheelsets": wheelsets,
        "steps": stats.as_dict(),
        "wall_time_s": float(stats.wall_time_s),
        "real_time_factor": float(stats.real_time_factor),
        "complete": bool(result.complete),
        "error": result.error,
        "t_reached_s": float(getattr(stats, "t_reached_s", t[-1] if t.size else 0.0)),
        "steady_window_s": STEADY_WINDOW_S,
        "timeseries_units": {**{k: result.column_info.get(k, ("", ""))[0] for k in cols},
                             **{k: v[1] for k, v in wear_columns(
                                 cols, scenario_coefficients(sc)).items()}},
        "wear": wear_summary(cols, scenario_coefficients(sc), side, steady, peak),
    }


# ---------------------------------------------------------------------- schema
#: the summaries of other kinds of sweep point (``"kind"`` key) -> their schema
KIND_SCHEMAS = {"stability": SCHEMA_PATH.with_name("stability_summary.schema.json")}


def load_schema(path: Path = SCHEMA_PATH) -> dict:
    """A summary schema, its local ``{"$ref": "#/$defs/<name>"}`` replaced by the definition."""
    schema = json.loads(path.read_text(encoding="utf-8"))
    defs = schema.get("$defs", {})

    def inline(node: Any) -> Any:
        if isinstance(node, dict):
            ref = node.get("$ref", "")
            body = {k: inline(v) for k, v in node.items() if k != "$ref"}
            if ref.startswith("#/$defs/"):
                return {**inline(defs[ref.removeprefix("#/$defs/")]), **body}
            return body
        return [inline(v) for v in node] if isinstance(node, list) else node
    return inline(schema)


_JSON_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}


def _type_ok(value: Any, typ: str) -> bool:
    if typ == "number":
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if typ == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, _JSON_TYPES[typ])


def validate_against(value: Any, schema: Mapping[str, Any], where: str = "$") -> list[str]:
    """Problems of ``value`` against the JSON-schema subset used by summary.schema.json."""
    problems: list[str] = []
    types = schema.get("type")
    if types is not None:
        tl = [types] if isinstance(types, str) else list(types)
        if not any(_type_ok(value, t) for t in tl):
            return [f"{where}: {value!r} is not of type {' or '.join(tl)}"]
    if isinstance(value, dict):
        props = schema.get("properties", {})
        for key in schema.get("required", []):
            if key not in value:
                problems.append(f"{where}: missing key {key!r}")
        for key, v in value.items():
            if key in props:
                problems.extend(validate_against(v, props[key], f"{where}.{key}"))
            elif schema.get("additionalProperties", True) is False:
                problems.append(f"{where}: unexpected key {key!r}")
    if isinstance(value, list):
        if "minItems" in schema and len(value) < schema["minItems"]:
            problems.append(f"{where}: {len(value)} items, at least {schema['minItems']}")
        if "maxItems" in schema and len(value) > schema["maxItems"]:
            problems.append(f"{where}: {len(value)} items, at most {schema['maxItems']}")
        if "items" in schema:
            for k, item in enumerate(value):
                problems.extend(validate_against(item, schema["items"], f"{where}[{k}]"))
    return problems


def validate_summary(summary: Mapping[str, Any]) -> list[str]:
    """Every problem of a summary against ``summary.schema.json`` (empty: valid); a
    summary with a ``kind`` of :data:`KIND_SCHEMAS` (a stability sweep point's,
    ``stability_summary.schema.json``) against that kind's schema."""
    kind = summary.get("kind") if isinstance(summary, Mapping) else None
    return validate_against(summary, load_schema(KIND_SCHEMAS.get(kind, SCHEMA_PATH)))


# ---------------------------------------------------------------------- writing
def timeseries_table(columns: Mapping[str, np.ndarray],
                     column_info: Mapping[str, tuple[str, str]] | None = None) -> Any:
    """The Arrow table of ``columns``, each field with ``unit`` and ``description``
    metadata, the schema with the pandas ``attrs`` (module docstring)."""
    import pyarrow as pa  # deferred: pyarrow (reading and validating summaries need none)

    info = column_info or {}
    fields, arrays = [], []
    for name, values in columns.items():
        arr = pa.array(np.asarray(values))
        unit, description = info.get(name, ("", ""))
        fields.append(pa.field(name, arr.type,
                               metadata={"unit": unit, "description": description}))
        arrays.append(arr)
    attrs = {"units": {n: info.get(n, ("", ""))[0] for n in columns},
             "descriptions": {n: info.get(n, ("", ""))[1] for n in columns}}
    schema = pa.schema(fields, metadata={"PANDAS_ATTRS": json.dumps(attrs)})
    return pa.Table.from_arrays(arrays, schema=schema)


def write_timeseries(path: Path, columns: Mapping[str, np.ndarray],
                     column_info: Mapping[str, tuple[str, str]] | None = None) -> Path:
    import pyarrow.parquet as pq  # deferred: pyarrow

    table = timeseries_table(columns, column_info)

    def w(tmp: Path) -> None:
        pq.write_table(table, tmp, compression="zstd")
    return atomic_write(path, w)


def with_wear_columns(result: Result) -> tuple[dict, dict]:
    """The run's columns and column info plus the per-patch wear and RCF columns
    (:mod:`.wear_results`, computed from the recorded T-gamma and area columns)."""
    columns, info = dict(result.columns), dict(result.column_info)
    for name, (values, unit, desc) in wear_columns(
            columns, scenario_coefficients(result.scenario)).items():
        columns[name] = values
        info[name] = (unit, desc)
    return columns, info


def clear_results(out_dir: Path) -> None:
    """Remove the summary of an earlier run so a crash cannot leave it looking current."""
    (Path(out_dir) / "summary.json").unlink(missing_ok=True)


def write_results(result: Result, out_dir: Path, *, plots: bool = True) -> list[Path]:
    """Write every result file atomically, ``summary.json`` last; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    columns, info = with_wear_columns(result)
    written = [write_timeseries(out / "timeseries.parquet", columns, info)]
    events = {
        "mode_changes": [vars(m) for m in result.stats.mode_changes],
        "rejections": [{**vars(r), "wheelsets": list(r.wheelsets)}
                       for r in result.stats.rejections],
    }
    written.append(write_json(out / "events.json", events))
    if plots and len(result.columns.get("t_s", ())):
        written.extend(plot_all(result, out))
    summary = result.summary or summarize(result)
    result.summary = summary
    written.append(write_json(out / "summary.json", summary))
    return written
