"""Microseconds per communication step of each FMU's model code, the slaves run standalone.

Each slave (Track, TrackIrregular, WheelRail, Vehicle) is instantiated in-process from
the source tree and driven for ``--steps`` steps after a warm-up: inputs set through
``set_real`` (not timed), then timed separately ``get_real`` of every Real output
(which runs the model's ``update_outputs``) and ``do_step`` (``step``). Both include
the slave base's own bookkeeping (a few us, the same in both trees); the difference
between two trees is the model code. The inputs:

* Track, TrackIrregular: the seven stations running at 13.7 m/s along the default
  layout (entry spiral and curve; irregularities past their run-in);
* WheelRail (new AAR on the worn rail, the table of the built WheelRail.fmu):
  wheelsets swept across both flange onsets with noise, so single- and two-point
  contact alternate, steps of 0.5 and 0.75 ms;
* Vehicle (conventional truck): a ramp spiral and the linear-creep stand-in of
  ``analysis/vehicle_standalone`` as contact forces.

Every measurement is a child process per tree and path (``RAILCOSIM_JIT=1``:
compiled kernels, ``0``: numpy paths), the trees alternated ``--repeat`` times;
medians are printed, and with ``--baseline DIR`` (another checkout with its own
``.venv`` and built FMUs) the ratio this tree / baseline.

    .venv/bin/python benchmarks/bench_fmu_models.py [--steps 600] [--repeat 3]
    .venv/bin/python benchmarks/bench_fmu_models.py --baseline ../base
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FMUS = ("track", "track_irregular", "wheelrail", "vehicle")
V = 13.716
OFFSETS = np.array([0.0, -2.6, -15.8, -18.4, -1.3, -17.1, -9.2])


def _vrs(s, name: str) -> list[int]:
    return [vr for vr, var in s.vars.items() if var.name.partition("[")[0] == name]


def _outputs(s) -> list[int]:
    return [vr for vr, var in s.vars.items()
            if var.causality.name == "output" and type(var).__name__ == "Real"]


def _start(s, **params) -> None:
    s.setup_experiment(0.0, None, None)
    s.enter_initialization_mode()
    for name, value in params.items():
        s.v[name][...] = value
    s.exit_initialization_mode()


def _table_dir(root: Path) -> str:
    """The built-in new AAR table of ``root``'s built WheelRail.fmu, unpacked."""
    out = Path(tempfile.mkdtemp(prefix="bench-table-"))
    with zipfile.ZipFile(root / "build" / "fmus" / "WheelRail.fmu") as z:
        for name in z.namelist():
            if name.endswith(("data/new_aar.csv", "data/new_aar.json")):
                (out / Path(name).name).write_bytes(z.read(name))
    return str(out / "new_aar.csv")


def _timed(s, n: int, set_inputs) -> tuple[float, float]:
    """us per step of get_real(outputs) and of do_step over ``n`` steps."""
    outs = _outputs(s)
    t_out = t_step = 0.0
    t = 0.0
    for k in range(n):
        h = 7.5e-4 if k % 3 else 5e-4
        set_inputs(k, t)
        t0 = time.perf_counter()
        s.get_real(outs)
        t1 = time.perf_counter()
        s.do_step(t, h)
        t_step += time.perf_counter() - t1
        t_out += t1 - t0
        t += h
    if s._failed:
        raise SystemExit(f"{s.instance_name}: {s._failed}")
    return 1e6 * t_out / n, 1e6 * t_step / n


def measure(fmu: str, steps: int, root: Path) -> tuple[float, float]:
    """The two timings of one FMU (after as many warm-up steps)."""
    if fmu in ("track", "track_irregular"):
        if fmu == "track":
            from railcosim.fmus.track.slave import TrackSlave as cls
        else:
            from railcosim.fmus.track.irregular_slave import TrackIrregularSlave as cls
        s = cls(instance_name=fmu)
        _start(s)
        s_in = _vrs(s, "s_station")

        def inputs(k, t):
            s.set_real(s_in, list(35.0 + V * (t + 0.01 * k * 7.5e-4) + OFFSETS))
    elif fmu == "wheelrail":
        from railcosim.fmus.wheelrail.slave import WheelRailSlave

        s = WheelRailSlave(instance_name=fmu)
        _start(s, table_file=_table_dir(root))
        rng = np.random.default_rng(0)
        vrs = {n: _vrs(s, n) for n in ("y_ws", "vy_ws", "dpsi_ws", "psi_ws")}

        def inputs(k, t):
            s.set_real(vrs["y_ws"], list(-0.009 * np.sin(k / 40.0) + rng.normal(0, 2e-5, 4)))
            for name, sd in (("vy_ws", 2e-3), ("dpsi_ws", 2e-3), ("psi_ws", 1e-3)):
                s.set_real(vrs[name], list(rng.normal(0.0, sd, 4)))
    else:
        from railcosim.analysis import vehicle_standalone as analysis
        from railcosim.fmus.vehicle.eom import station_positions
        from railcosim.fmus.vehicle.slave import VehicleSlave

        s = VehicleSlave(instance_name=fmu)
        _start(s, speed=V)
        track = analysis.RampSpiral(start=0.5, length=5.0,
                                    phi_c=analysis.balance_cant(V, 175.26))
        contact = analysis.LinearContact()
        names = ("Fy_ws", "Mz_ws", "Tspin_ws", "dFy_dvy_ws", "dMz_ddpsi_ws",
                 "dTspin_domega_ws", "kappa", "dkappa_ds", "phi_se", "dphi_se_ds")
        vrs = {n: _vrs(s, n) for n in names}

        def inputs(k, t):
            kap, dkap, ph, dph = track.at(station_positions(s.params, V * (t % 1.0)))
            Fy, Mz, Ts, J = contact.forces(s.x, kap[0:4], s.params, V)
            for name, val in zip(names, (Fy, Mz, Ts, *J, kap, dkap, ph, dph), strict=True):
                s.set_real(vrs[name], list(np.asarray(val, dtype=float)))
    _timed(s, steps, inputs)  # warm-up (and the compile, if any)
    return _timed(s, steps, inputs)


def _child(steps: int) -> None:
    out = {fmu: measure(fmu, steps, Path.cwd()) for fmu in FMUS}  # cwd: the tree measured
    print("RESULT " + json.dumps(out))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--baseline", type=Path, help="another checkout, measured alternately")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.steps)
        return 0
    trees = {"this tree": (sys.executable, ROOT)}
    if args.baseline:
        base = args.baseline.resolve()
        trees["baseline"] = (str(base / ".venv" / "bin" / "python"), base)
    runs: dict[tuple[str, str], list[dict]] = {}
    for _ in range(args.repeat):
        for jit in ("1", "0"):
            for name, (python, root) in trees.items():
                proc = subprocess.run([python, str(Path(__file__)), "--child", "--steps",
                                       str(args.steps)], capture_output=True, text=True,
                                      cwd=root, env={**os.environ, "RAILCOSIM_JIT": jit})
                line = next((ln for ln in proc.stdout.splitlines()
                             if ln.startswith("RESULT ")), None)
                if line is None:
                    raise SystemExit(f"{name}, RAILCOSIM_JIT={jit}: {proc.stderr[-800:]}")
                runs.setdefault((name, jit), []).append(json.loads(line[7:]))
    print(f"us per step (median of {args.repeat}; get_real of the outputs = update_outputs, "
          f"do_step = step; {args.steps} steps)")
    head = f"{'FMU':16s} {'path':8s}" + "".join(f"{n + ' out/step/total':>30s}" for n in trees)
    print(head + ("   ratio (total)" if args.baseline else ""))
    for fmu in FMUS:
        for jit, path in (("1", "compiled"), ("0", "numpy")):
            cells, totals = [], []
            for name in trees:
                o = float(np.median([r[fmu][0] for r in runs[(name, jit)]]))
                st = float(np.median([r[fmu][1] for r in runs[(name, jit)]]))
                cells.append(f"{o:10.1f}{st:9.1f}{o + st:10.1f}")
                totals.append(o + st)
            ratio = f"   {totals[0] / totals[1]:.2f}" if args.baseline else ""
            print(f"{fmu:16s} {path:8s}" + "".join(f"{c:>30s}" for c in cells) + ratio)
    return 0


if __name__ == "__main__":
    sys.exit(main())
