"""Stability sweeps: ``railcosim sweep --study stability``, a grid of linear analyses on Dask.

Each grid point linearises the scenario's vehicle about centred running on tangent
track (model.md §5.1, ``stability.StabilityModel``) with both readings of the yaw
friction damper (``damper_in_band``, ``damper_removed``, §5.6):

* when the sweep varies the speed (``--vary speed=30m/s,40m/s``), at that speed: the
  least-damped eigenvalue's real part [1/s], frequency [Hz], damping ratio, mode and
  whether every real part is <= 0;
* otherwise over the study's speed range (``--speeds``, default 20 … 250 mph): the
  critical speed, its frequency and mode (``stability.scan``, §5.4).

Keys a point reads besides the speed: the vehicle's Table 1 parameters as
``vehicle.<key>`` (``vehicle.k_px=1.2e5 lb/ft,2.4e5 lb/ft``, in the units of the
vehicle parameter files, given to the Vehicle FMU's ``overrides`` as a run would
give them), the scenario keys that change the linear model (truck, profile pair,
rails, creep law, FMU parameters; the friction coefficient with the saturated
reading). Keys that cannot change it (the track's geometry: the analysis is on
tangent track; the drive torque: free rolling; run, output and step settings) are
refused, since every row would be the same.

The points run through ``sweep.execute`` (resume, failure as a row, Dask); each
writes ``<out>/points/<id>/`` with ``stability.json``, ``eigenvalues.csv`` and, last,
``summary.json`` (``kind: "stability"``, ``stability_summary.schema.json``); the
table is ``<out>/stability_sweep.parquet`` / ``.csv``.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from railcosim.fmus.vehicle.parameter_set import SCHEMA as VEHICLE_SCHEMA

from ..errors import ScenarioError, SweepError
from ..report.files import write_json
from ..report.run_folder import read_summary
from .scenario import load_scenario
from .scenario_schema import SCHEMA as SCENARIO_SCHEMA
from .scenario_spec import Scenario
from .scenario_values import parse_quantity
from .stability_run import (
    DAMPER_READINGS,
    StabilityError,
    parse_speed_range,
    run_stability,
    speed_grid,
    tangent_system,
    write_outputs,
)
from .sweep import RunTask, execute
from .sweep_grid import axis_values, build_grid, inputs_digest, resolve_key, run_id
from .vehicle_overrides import vehicle_override, vehicle_problem, with_vehicle_overrides

KIND = "stability"
TABLE = "stability_sweep"
POINTS = "points"
SPEED_KEY = "vehicle.speed"
DEFAULT_SPEEDS = "20..250 mph"
DEFAULT_N_SPEEDS = 24
#: scenario keys that read something the linear model has (model.md §5.1); the
#: others of their sections cannot change a point
READ_KEYS = ("track.rail_stiffness", "track.rail_damping", "vehicle.truck",
             "contact.profile", "contact.creep_law")
_WHY_NOT = {
    "track": "the analysis is about centred running on tangent track (model.md §5.1): the "
             "track's geometry does not enter; its rails do (track.rail_stiffness, "
             "track.rail_damping)",
    "vehicle": "the analysis is free rolling (model.md §5.1): the drive torque does not enter",
    "run": "a linear analysis integrates nothing: run settings do not enter",
    "output": "a linear analysis records no time histories: output settings do not enter",
    "step": "a linear analysis takes no time steps: step settings do not enter",
}


@dataclass(frozen=True)
class StabilityStudy:
    """What every point of a stability sweep shares (SI)."""

    speeds_m_s: tuple[float, ...]  #: the range's grid, used when the speed is not varied
    linear_creep: bool = True
    fmu_dir: str | None = None

    def digest_data(self) -> dict[str, Any]:
        """What a point's result depends on beyond the scenario (for resume)."""
        return {"study": KIND, "speeds_m_s": list(self.speeds_m_s),
                "linear_creep": self.linear_creep}


def make_study(speeds: str = DEFAULT_SPEEDS, n_speeds: int = DEFAULT_N_SPEEDS, *,
               saturated: bool = False, fmu_dir: Path | str | None = None) -> StabilityStudy:
    """The study from the command's options (``--speeds 20..250 mph``, ``--n-speeds``)."""
    grid = speed_grid(*parse_speed_range(speeds), n_speeds)
    return StabilityStudy(speeds_m_s=tuple(float(v) for v in grid), linear_creep=not saturated,
                          fmu_dir=None if fmu_dir is None else str(fmu_dir))


# ---------------------------------------------------------------------- keys
def vehicle_keys() -> list[str]:
    """The Table 1 keys a stability sweep varies as ``vehicle.<key>`` (scalars the model uses)."""
    return [k for k, spec in VEHICLE_SCHEMA.items() if spec.used and not spec.is_list]


def study_key(raw: str) -> tuple[str | None, str | None]:
    """``(key, None)`` for the speed or a vehicle parameter (``vehicle.k_px`` or bare
    ``k_px``); ``(None, problem)`` for a ``vehicle.<name>`` that is neither; ``(None, None)``
    for anything else (a scenario key)."""
    raw = raw.strip()
    resolved = resolve_key(raw)[0]
    if resolved == SPEED_KEY:
        return SPEED_KEY, None
    keys = vehicle_keys()
    if resolved is None and raw in keys:
        return f"vehicle.{raw}", None
    if not raw.startswith("vehicle.") or resolved is not None:
        return None, None
    name = raw.removeprefix("vehicle.")
    if name in keys:
        return raw, None
    near = difflib.get_close_matches(name, [*SCENARIO_SCHEMA["vehicle"], *keys], n=1, cutoff=0.5)
    hint = f"; did you mean 'vehicle.{near[0]}'?" if near else ""
    return None, (f"unknown key {raw!r}{hint} (vehicle keys of a stability sweep: "
                  f"vehicle.speed, vehicle.truck and vehicle.<Table 1 key>: "
                  f"{', '.join(keys)})")


def unread_key_problem(key: str, study: StabilityStudy) -> str | None:
    """Why a (resolved) scenario key cannot change a stability point, or None."""
    section = key.split(".", 1)[0]
    if key == "contact.friction":
        if study.linear_creep:
            return ("with linear creep (the default) the friction coefficient does not enter "
                    "(model.md §5.1); add --saturated-tangent to linearise the saturated creep "
                    "law, which reads it")
        return None
    if section in _WHY_NOT and key not in READ_KEYS:
        return _WHY_NOT[section]
    return None


# ---------------------------------------------------------------------- values
def speed_value(item: str, text: str) -> tuple[float | None, str | None]:
    """A varied speed in m/s (a unit is required, any magnitude > 0), or its problem."""
    if text.strip() == "balance":
        return None, (f"--vary {item!r}: 'balance' is not a speed here: the analysis is on "
                      "tangent track, which has no balance speed; give speeds with a unit, "
                      "e.g. speed=30m/s,40m/s")
    v, err = parse_quantity(text, "m/s")
    if err:
        return None, f"--vary {item!r}: speed {text!r}: {err}"
    if not (math.isfinite(v) and v > 0.0):
        return None, f"--vary {item!r}: speed {text!r} ({v:g} m/s): allowed > 0 m/s"
    return v, None


# ---------------------------------------------------------------------- grid
@dataclass
class _Axis:
    key: str
    item: str
    values: list[str]
    #: per value: the run function's speed [m/s] or the Vehicle override piece
    speeds: list[float] = field(default_factory=list)
    pieces: list[str] = field(default_factory=list)


def item_key(item: str) -> str | None:
    """The key a ``--vary`` item varies, as the table names it (None: unknown)."""
    raw = item.split("=", 1)[0]
    return study_key(raw)[0] or resolve_key(raw)[0]


def _study_axes(vary: Sequence[str], path: Path, sets: Mapping[str, str], base: Scenario,
                study: StabilityStudy) -> tuple[list[_Axis], list[str], list[str]]:
    """The speed and vehicle axes, the scenario ``--vary`` items, and the problems."""
    axes: list[_Axis] = []
    scenario_items: list[str] = []
    problems: list[str] = []
    seen: dict[str, str] = {}
    for item in vary:
        if "=" not in item:
            scenario_items.append(item)  # parse_vary names it
            continue
        raw = item.split("=", 1)[0]
        key, err = study_key(raw)
        if err:
            problems.append(f"--vary {item!r}: {err}")
            continue
        if key is None:
            resolved = resolve_key(raw)[0]
            why = resolved and unread_key_problem(resolved, study)
            if why:
                problems.append(f"--vary {item!r}: {resolved} cannot change a stability "
                                f"point: {why}")
            else:
                scenario_items.append(item)
            continue
        values, err = axis_values(item, key, seen)
        if err:
            problems.append(err)
            continue
        axis = _Axis(key, item, values)
        for text in values:
            if key == SPEED_KEY:
                v, err = speed_value(item, text)
                axis.speeds.append(v if v is not None else math.nan)
            else:
                piece = vehicle_override(key.removeprefix("vehicle."), text)
                axis.pieces.append(piece)
                sc = load_scenario(path, with_vehicle_overrides(sets, base, [piece]))
                err = vehicle_problem(sc, study.fmu_dir)
                err = err and f"--vary {key}={text}: {err}"
            if err:
                problems.append(err)
        axes.append(axis)
    return axes, scenario_items, problems


def build_stability_grid(scenario: Path | str, vary: Sequence[str], out_dir: Path | str,
                         sets: Mapping[str, str] | None = None,
                         study: StabilityStudy | None = None) -> list[RunTask]:
    """The tasks of a stability sweep, every key and value validated before anything runs.

    Scenario keys are checked and combined by :func:`sweep.build_grid`; the speed and
    the vehicle keys here. All problems are raised together as one :class:`SweepError`.
    """
    study = study or make_study()
    path = Path(scenario).resolve()
    sets = dict(sets or {})
    try:
        base = load_scenario(path, sets)
    except ScenarioError as exc:
        raise SweepError(f"the base scenario does not load: {exc}") from exc
    if not vary:
        raise SweepError("no --vary given: a sweep needs at least one --vary key=v1,v2,... "
                         "(e.g. --vary speed=30m/s,40m/s)")
    try:
        tangent_system(base, fmu_dir=None if study.fmu_dir is None else Path(study.fmu_dir))
    except StabilityError as exc:
        raise SweepError(str(exc)) from exc
    axes, scenario_items, problems = _study_axes(vary, path, sets, base, study)
    bases: list[tuple[dict[str, str], dict[str, str]]] = [({}, sets)]
    grid_error = ""
    if scenario_items:
        try:
            bases = [(dict(t.params), dict(t.overrides))
                     for t in build_grid(path, scenario_items, out_dir, sets)]
        except SweepError as exc:
            grid_error = str(exc)
    if problems or grid_error:
        text = (f"{len(problems)} problem(s) in the stability sweep (nothing was run):\n  - "
                + "\n  - ".join(problems)) if problems else ""
        raise SweepError("\n".join(t for t in (text, grid_error) if t))
    position = {item_key(item): i for i, item in enumerate(vary)}  # the --vary order
    tasks = []
    for params0, overrides0 in bases:
        sc0 = load_scenario(path, overrides0)
        digest0 = inputs_digest(path, overrides0)
        for combo in itertools.product(*(range(len(a.values)) for a in axes)):
            params = dict(params0)
            pieces: list[str] = []
            run_args: dict[str, str] = {}
            for axis, i in zip(axes, combo, strict=True):
                params[axis.key] = axis.values[i]
                if axis.key == SPEED_KEY:
                    run_args["speed_m_s"] = repr(axis.speeds[i])
                else:
                    pieces.append(axis.pieces[i])
            params = dict(sorted(params.items(), key=lambda kv: position.get(kv[0], 0)))
            overrides = with_vehicle_overrides(overrides0, sc0, pieces)
            rid = run_id(params)
            digest = hashlib.sha1(json.dumps(
                [digest0, sorted(overrides.items()), sorted(run_args.items()),
                 study.digest_data()]).encode("utf-8")).hexdigest()
            tasks.append(RunTask(run_id=rid, scenario_path=str(path),
                                 out_dir=str(Path(out_dir).resolve() / POINTS / rid),
                                 overrides=tuple(overrides.items()),
                                 params=tuple(params.items()), inputs_digest=digest,
                                 run_args=tuple(run_args.items())))
    return tasks


# ---------------------------------------------------------------------- one point
def point_summary(run: Any, sc: Scenario, speed_m_s: float | None) -> dict[str, Any]:
    """The point's ``summary.json`` (``stability_summary.schema.json``) from its
    ``stability_run.StabilityRun``."""
    out: dict[str, Any] = {
        "kind": KIND, "scenario": sc.name, "truck": sc.truck, "profile": sc.profile,
        "track": "tangent", "creep": "linear" if run.linear_creep else "saturated_tangent",
        "speed_m_s": speed_m_s, "speed_low_m_s": float(run.speeds[0]),
        "speed_high_m_s": float(run.speeds[-1]), "n_speeds": len(run.speeds),
    }
    for reading, scan in run.scans.items():
        entry: dict[str, Any] = dict.fromkeys(
            ("least_damped_re_1_per_s", "least_damped_frequency_Hz",
             "least_damped_damping_ratio", "least_damped_mode", "stable", "critical_speed_m_s",
             "critical_frequency_Hz", "critical_mode", "unstable_at_every_speed"))
        if speed_m_s is not None:
            m = scan.results[0].least_damped
            entry.update(least_damped_re_1_per_s=m.eigenvalue.real,
                         least_damped_frequency_Hz=m.frequency_Hz,
                         least_damped_damping_ratio=m.damping_ratio,
                         least_damped_mode=m.label(3), stable=bool(m.eigenvalue.real <= 0.0))
        else:
            cm = scan.critical_mode
            entry.update(critical_speed_m_s=scan.critical_speed,
                         critical_frequency_Hz=None if cm is None else cm.frequency_Hz,
                         critical_mode=None if cm is None else cm.label(3),
                         unstable_at_every_speed=scan.unstable_everywhere,
                         stable=scan.critical_speed is None and not scan.unstable_everywhere)
        out[reading] = entry
    out.update(wall_time_s=run.wall_time_s, complete=True, error=None)
    return out


def stability_point(scenario: Scenario, out_dir: Path, *, study: StabilityStudy,
                    speed_m_s: str | None = None) -> dict[str, Any]:
    """The run function of a stability sweep (``sweep.execute``): analyse, write, summarise.

    ``speed_m_s`` (the task's ``run_args``, text of a float): the point's speed; without
    it the study's speed range is scanned for the critical speed.
    """

    out = Path(out_dir)
    (out / "summary.json").unlink(missing_ok=True)
    speed = None if speed_m_s is None else float(speed_m_s)
    speeds = [speed] if speed is not None else list(study.speeds_m_s)
    run = run_stability(scenario, speeds, readings=DAMPER_READINGS,
                        linear_creep=study.linear_creep,
                        fmu_dir=None if study.fmu_dir is None else Path(study.fmu_dir))
    write_outputs(run, out, plots=False)
    summary = point_summary(run, scenario, speed)
    write_json(out / "summary.json", summary)
    return summary


def run_function(study: StabilityStudy) -> Any:
    """The picklable run function of :func:`sweep.execute` for ``study``."""
    return partial(stability_point, study=study)


def execute_stability(tasks: Sequence[RunTask], out_dir: Path | str, study: StabilityStudy,
                      **kw: Any) -> list[dict]:
    """:func:`sweep.execute` with the stability run function, table ``stability_sweep``."""
    return execute(tasks, out_dir, table=TABLE, run_fn=run_function(study), **kw)


# ---------------------------------------------------------------------- reporting
def result_rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per point: its parameters, status and, per reading, the summary's figures (SI)."""
    rows = []
    for rec in records:
        s = read_summary(Path(rec.get("out_dir", ""))) if rec.get("out_dir") else None
        rows.append({"run_id": rec["run_id"], "params": dict(rec.get("params") or {}),
                     "status": rec["status"], "error": rec.get("error"), "summary": s})
    return rows


def _cell(v: Any, fmt: str) -> str:
    return "—" if v is None else format(v, fmt)


def table_lines(records: Sequence[Mapping[str, Any]]) -> list[str]:
    """A plain-text table of the sweep's results, one line per point."""
    rows = result_rows(records)
    if not rows:
        return []
    keys = list(dict.fromkeys(k for r in rows for k in r["params"]))
    at_speed = SPEED_KEY in keys
    short = {"damper_in_band": "in band", "damper_removed": "removed"}
    if at_speed:
        cols = [(f"{short[rd]}: {c}", rd, f, fmt) for rd in DAMPER_READINGS
                for c, f, fmt in (("Re [1/s]", "least_damped_re_1_per_s", "+.4f"),
                                  ("f [Hz]", "least_damped_frequency_Hz", ".3f"),
                                  ("zeta", "least_damped_damping_ratio", "+.4f"),
                                  ("stable", "stable", ""))]
    else:
        cols = [(f"{short[rd]}: {c}", rd, f, fmt) for rd in DAMPER_READINGS
                for c, f, fmt in (("v_crit [m/s]", "critical_speed_m_s", ".2f"),
                                  ("f [Hz]", "critical_frequency_Hz", ".3f"))]
    header = keys + [c[0] for c in cols]
    body = []
    for r in rows:
        line = [r["params"].get(k, "") for k in keys]
        s = r["summary"]
        if s is None:
            line.append(f"failed: {(r['error'] or 'no summary').splitlines()[0][:160]}")
        else:
            for _, rd, f, fmt in cols:
                v = s[rd][f]
                if f == "critical_speed_m_s" and v is None:
                    v = "unstable" if s[rd]["unstable_at_every_speed"] else "stable"
                    line.append(v)
                    continue
                line.append("yes" if v is True else "no" if v is False else _cell(v, fmt))
        body.append(line)
    ok = [line for line in body if len(line) == len(header)]
    widths = [max(len(str(x[i])) for x in [header, *ok]) for i in range(len(header))]
    out = ["  ".join(str(h).rjust(w) for h, w in zip(header, widths, strict=True))]
    for line in body:  # a failed point: its parameters, then its error unpadded
        out.append("  ".join([str(x).rjust(w) for x, w in zip(line, widths, strict=False)]
                             + [str(x) for x in line[len(widths):]]))
    return out


def table_paths(out_dir: Path | str) -> tuple[Path, Path]:
    out = Path(out_dir)
    return out / f"{TABLE}.parquet", out / f"{TABLE}.csv"


__all__ = ["KIND", "POINTS", "SPEED_KEY", "TABLE", "StabilityStudy", "build_stability_grid",
           "execute_stability", "make_study", "point_summary", "run_function",
           "stability_point", "table_lines"]
