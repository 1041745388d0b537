"""``railcosim stability``: a scenario's vehicle on tangent track over a speed range
(docs/model.md §5).

Writes ``stability.json`` (one entry per damper reading: critical speed, frequency,
mode, the eigenvalues at every speed), ``eigenvalues.csv`` and the plots
``root_locus.png`` and ``growth_rate.png``.
"""

from __future__ import annotations

import csv
import json
import math
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from railcosim.analysis import stability as analysis
from railcosim.analysis.errors import StabilityError as AnalysisStabilityError
from railcosim.analysis.stability import (
    DAMPER_READINGS,
    SpeedScan,
    StabilityModel,
    scan,
    scan_to_json,
)
from railcosim.fmus.common.units import MPH

from ..cosim.interface_check import fmu_file_problems
from ..cosim.system import SystemDescription
from ..engines.reference_system import model_inputs
from ..errors import RailcosimError
from .scenario_spec import Scenario
from .scenario_values import ureg


class StabilityError(RailcosimError, ValueError):
    """A stability analysis that cannot be made as asked (bad range, curved track...);
    the analysis's own :class:`railcosim.analysis.errors.StabilityError` is raised as
    this one, with its message."""


_RANGE = re.compile(r"^\s*([-+0-9.eE]+)\s*\.\.\s*([-+0-9.eE]+)\s*(.*)$")


def parse_speed_range(text: str) -> tuple[float, float]:
    """``"20..250 mph"`` (unit optional, default mph) → (lo, hi) in m/s, checked."""
    m = _RANGE.match(text or "")
    if m is None:
        raise StabilityError(f"--speeds {text!r}: expected LOW..HIGH UNIT, e.g. '20..250 mph' "
                             "or '10..110 m/s'")
    unit = m.group(3).strip() or "mph"
    try:
        lo, hi = float(m.group(1)), float(m.group(2))
        factor = float(ureg().Quantity(1.0, unit).to("m/s").magnitude)
    except Exception as exc:
        raise StabilityError(f"--speeds {text!r}: {exc}; expected e.g. '20..250 mph'") from exc
    lo, hi = lo * factor, hi * factor
    if not (lo > 0 and hi > 0):
        raise StabilityError(f"--speeds {text!r}: speeds must be > 0 (got {lo:g} .. {hi:g} m/s)")
    if hi <= lo:
        raise StabilityError(f"--speeds {text!r}: the range is empty (the upper end must "
                             "exceed the lower)")
    return lo, hi


def speed_grid(v_lo: float, v_hi: float, n: int) -> np.ndarray:
    """``n`` speeds from ``v_lo`` to ``v_hi`` [m/s], checked (:func:`analysis.speed_grid`)."""
    try:
        return analysis.speed_grid(v_lo, v_hi, n)
    except AnalysisStabilityError as exc:
        raise StabilityError(str(exc)) from exc


def tangent_system(sc: Scenario, use_scenario_track: bool = False,
                   fmu_dir: Path | None = None) -> SystemDescription:
    """The scenario's system for the linearisation; the track inputs are always tangent.

    With ``use_scenario_track`` a curved layout is refused (the analysis linearises
    about centred running, which exists on tangent track only).
    """
    # deferred: fmpy and the engines (study.runner); a Dask worker unpickling a stability
    # task imports this module (via study.vehicle_overrides), the runner loads only when it runs
    from .runner import build_system

    if use_scenario_track and sc.track.layout != "tangent":
        raise StabilityError(
            f"scenario {sc.name}: track.layout = {sc.track.layout!r} (radius "
            f"{sc.track.radius_m:.1f} m): the stability analysis linearises about centred "
            "running on tangent track and does not support curving equilibria; leave out "
            "--on-scenario-track to analyse the vehicle on tangent track with the scenario's "
            "rails")
    system = build_system(sc, fmu_dir)
    missing = fmu_file_problems({c.role: c.path for c in system.components.values()})
    if missing:
        raise StabilityError("the analysis reads the FMUs' parameter names: "
                             + "; ".join(missing))
    return system


@dataclass
class StabilityRun:
    scenario: str
    speeds: np.ndarray
    scans: dict[str, SpeedScan]
    wall_time_s: float
    overrides: Mapping[str, float]
    linear_creep: bool
    #: the Vehicle FMU's ``overrides`` text the scenario gives (``--vehicle-param`` included)
    vehicle_overrides: str = ""


def run_stability(sc: Scenario, speeds: Sequence[float], *,
                  readings: Sequence[str] = DAMPER_READINGS,
                  overrides: Mapping[str, float] | None = None, linear_creep: bool = True,
                  use_scenario_track: bool = False,
                  fmu_dir: Path | None = None) -> StabilityRun:
    """Scan every damper reading of ``sc``'s vehicle over ``speeds`` [m/s]."""
    wall = time.perf_counter()
    inputs = model_inputs(tangent_system(sc, use_scenario_track, fmu_dir))
    scans = {}
    try:
        for reading in readings:
            sm = StabilityModel(inputs, reading, dict(overrides or {}),
                                linear_creep=linear_creep)
            scans[reading] = scan(sm.linearise, speeds, reading)
    except AnalysisStabilityError as exc:
        raise StabilityError(str(exc)) from exc
    return StabilityRun(scenario=sc.name, speeds=np.asarray(speeds), scans=scans,
                        wall_time_s=time.perf_counter() - wall,
                        overrides=dict(overrides or {}), linear_creep=linear_creep,
                        vehicle_overrides=str(sc.fmu_parameters.get("vehicle", {})
                                              .get("overrides", "") or ""))


def paper_reading_note() -> str:
    return ("damper_removed is the paper's 'linear' stability most plausibly: a Coulomb "
            "damper has no linearisation about zero relative yaw rate other than its "
            "numerical viscous band, and only this reading gives the six vehicles nearly "
            "the same critical speed, as the paper says (model.md §5.6, §5.7); the "
            "nonlinear onset of the demo vehicle lies near the in-band value (§5.8)")


def to_json(run: StabilityRun) -> dict[str, Any]:
    out: dict[str, Any] = {
        "scenario": run.scenario, "track": "tangent",
        "creep": "linear (Kalker, no saturation)" if run.linear_creep
        else "saturated law, tangent at the centred state",
        "overrides_SI": dict(run.overrides), "vehicle_overrides": run.vehicle_overrides,
        "wall_time_s": run.wall_time_s,
        "paper_reading": paper_reading_note(),
    }
    for reading, sc in run.scans.items():
        out[reading] = scan_to_json(sc)
    return out


def write_outputs(run: StabilityRun, out: Path, plots: bool = True) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    path = out / "stability.json"
    path.write_text(json.dumps(to_json(run), indent=2) + "\n")
    written.append(path)
    path = out / "eigenvalues.csv"
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["reading", "speed_m_s", "re_1_per_s", "im_rad_per_s", "frequency_Hz",
                    "damping_ratio", "mode"])
        for reading, sc in run.scans.items():
            for r in sc.results:
                for m in r.modes:
                    w.writerow([reading, f"{r.V:.6g}", f"{m.eigenvalue.real:.8g}",
                                f"{m.eigenvalue.imag:.8g}", f"{m.frequency_Hz:.6g}",
                                f"{m.damping_ratio:.6g}", m.label(3)])
    written.append(path)
    if plots:
        written += _plots(run, out)
    return written


def _plots(run: StabilityRun, out: Path) -> list[Path]:
    import matplotlib.pyplot as plt  # deferred: matplotlib (only when plotting)

    paths = []
    for fig, name in ((root_locus_figure(run), "root_locus.png"),
                      (growth_rate_figure(run), "growth_rate.png")):
        fig.savefig(out / name)
        plt.close(fig)
        paths.append(out / name)
    return paths


def root_locus_figure(run: StabilityRun):  # noqa: ANN201 - a matplotlib Figure
    """Eigenvalues below 15 Hz per damper reading, coloured by speed (m/s, with the
    paper's mph on the colour bar's other side)."""
    import matplotlib  # deferred: matplotlib (only when plotting)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # deferred: matplotlib (Agg chosen first)

    readings = list(run.scans)
    # constrained layout: the figure title, the two-line panel titles and the colour bar
    # each get their own room (with plt.subplots' default they overlapped)
    fig, axes = plt.subplots(1, len(readings), figsize=(6 * len(readings), 4.8), dpi=110,
                             squeeze=False, layout="constrained")
    for ax, reading in zip(axes[0], readings, strict=True):
        sc = run.scans[reading]
        for r in sc.results:
            lam = np.array([m.eigenvalue for m in r.modes if m.frequency_Hz <= 15.0
                            and m.eigenvalue.real > -40.0])
            ax.scatter(lam.real, lam.imag / (2 * math.pi), s=6,
                       c=np.full(len(lam), r.V), cmap="viridis",
                       vmin=run.speeds[0], vmax=run.speeds[-1])
        ax.axvline(0.0, color="k", lw=0.6)
        vc = sc.critical_speed
        ax.set_title(f"{reading}\ncritical speed "
                     + ("none in range" if vc is None else f"{vc:.2f} m/s ({vc / MPH:.1f} mph)"))
        ax.set_xlabel("real part [1/s]")
        ax.set_ylabel("frequency [Hz]")
    sm = plt.cm.ScalarMappable(cmap="viridis", norm=plt.Normalize(run.speeds[0],
                                                                  run.speeds[-1]))
    bar = fig.colorbar(sm, ax=axes[0].tolist(), label="speed [m/s]")
    mph = bar.ax.secondary_yaxis("left", functions=(lambda v: v / MPH, lambda v: v * MPH))
    mph.set_ylabel("speed [mph]")
    fig.suptitle(f"{run.scenario}: root locus on tangent track (modes below 15 Hz)")
    return fig


def growth_rate_figure(run: StabilityRun):  # noqa: ANN201 - a matplotlib Figure
    """Largest real part against speed, m/s with the paper's mph on the top axis."""
    import matplotlib  # deferred: matplotlib (only when plotting)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # deferred: matplotlib (Agg chosen first)

    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110, layout="constrained")
    for reading, sc in run.scans.items():
        ax.plot(np.array(sc.speeds), sc.growth(), "o-", ms=3, label=reading)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("speed [m/s]")
    # the paper's unit on a second axis, as every railcosim plot (report/plots.py)
    top = ax.secondary_xaxis("top", functions=(lambda v: v / MPH, lambda v: v * MPH))
    top.set_xlabel("speed [mph]")
    ax.set_ylabel("largest real part [1/s]")
    ax.set_title(f"{run.scenario}: stability margin on tangent track")
    ax.legend()
    return fig


def summary_lines(run: StabilityRun) -> list[str]:
    lines = [f"{run.scenario}: tangent track, {len(run.speeds)} speeds "
             f"{run.speeds[0]:.2f} .. {run.speeds[-1]:.2f} m/s "
             f"({run.speeds[0] / MPH:.0f} .. {run.speeds[-1] / MPH:.0f} mph), "
             + ("linear creep" if run.linear_creep else "saturated creep (tangent)")
             + f"; wall {run.wall_time_s:.1f} s"]
    for reading, sc in run.scans.items():
        if sc.critical_speed is not None:
            m = sc.critical_mode
            lines.append(f"  {reading:15s} critical speed {sc.critical_speed:7.2f} m/s "
                         f"({sc.critical_speed / MPH:6.1f} mph), {m.frequency_Hz:.3f} Hz, "
                         f"{m.label(3)}")
        elif sc.unstable_everywhere:
            lines.append(f"  {reading:15s} UNSTABLE at every speed of the range: "
                         + "; ".join(sc.notes) + " (lower the range's lower end)")
        elif sc.notes:
            lines.append(f"  {reading:15s} " + "; ".join(sc.notes))
        else:
            lm = sc.results[-1].least_damped
            lines.append(f"  {reading:15s} stable over the whole range (least damped at the "
                         f"top speed: {lm.eigenvalue.real:+.3f} 1/s, {lm.frequency_Hz:.3f} Hz)")
    return lines


__all__ = ["DAMPER_READINGS", "MPH", "StabilityError", "StabilityRun", "parse_speed_range",
           "run_stability", "speed_grid", "summary_lines", "tangent_system", "to_json",
           "write_outputs"]
