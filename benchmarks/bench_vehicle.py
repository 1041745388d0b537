"""Cost of the vehicle model alone per simulated second (model.md §3.8).

Figures for a spiral entry at the paper's flange-contact communication step
h = 0.5 ms with the default RK4 sub-step h_sub = 0.1 ms (5 sub-steps, 20
derivative evaluations per step):

1. one derivative evaluation (``derivatives_prepared``),
2. pure model: spiral entry with the linear-creep stand-in of
   ``vehicle_standalone.run`` (numpy functions; inputs exchanged every step as a
   master does; the stand-in's own cost is included and is small),
3. the Vehicle slave in this process, numpy path (``RAILCOSIM_JIT=0``) and compiled
   kernels (``kernels.py``) side by side: the vehicle's own cost per step
   (``step`` + outputs) and the wall time per simulated second with the stand-in,
4. Vehicle.fmu through fmpy with the same linear-creep stand-in evaluated by the
   driving loop (get the connected outputs, set all inputs, doStep each step), both
   paths (the FMU runs in this interpreter and reads ``RAILCOSIM_JIT`` at
   initialisation); ``--fmu PATH``, default build/fmus/Vehicle.fmu (built there if
   missing).

The kernels' first call compiles them (or loads them from numba's on-disk cache):
printed separately, after which every figure is warm. For the compile time itself,
run with an empty cache: ``NUMBA_CACHE_DIR=$(mktemp -d)``.

Run: ``.venv/bin/python benchmarks/bench_vehicle.py [--design forced_steered]``
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from railcosim.analysis import vehicle_standalone as A
from railcosim.fmus.vehicle.affine import affine_step
from railcosim.fmus.vehicle.eom import (
    VehicleInputs,
    derivatives_prepared,
    frame_terms,
    station_positions,
)
from railcosim.fmus.vehicle.eom import initial_state as x0_of
from railcosim.fmus.vehicle.parameter_set import load_design
from railcosim.fmus.vehicle.slave import VehicleSlave

#: the two paths of the Vehicle slave, by the value of RAILCOSIM_JIT (common/jit.py)
PATHS = (("numpy", "0"), ("kernels", "1"))

V, H, H_SUB = 13.716, 5.0e-4, 1.0e-4


def _inputs() -> VehicleInputs:
    return VehicleInputs(V=V, T_drive=569.4, Fy=np.array([2e4, -1e4, 5e3, -2e3]),
                         Mz=np.full(4, 1e3), Tspin=np.full(4, -500.0),
                         kappa=np.full(7, 1 / 175.0), dkappa_ds=np.full(7, 1e-4),
                         phi_se=np.full(7, 0.1), dphi_se_ds=np.full(7, 1e-3))


def bench_model(design: str, t_sim: float = 2.0) -> float:
    p = load_design(design, "new_aar")
    track = A.RampSpiral(phi_c=A.balance_cant(V, 175.26))
    t0 = time.perf_counter()
    A.run(p, V, t_sim, h=H, h_sub=H_SUB, track=track, T_drive=569.4)
    return (time.perf_counter() - t0) / t_sim


def bench_eval(design: str, n: int = 20000) -> tuple[float, float]:
    """Seconds per derivative: element rows (V-14), affine form of the step (V-24)."""
    p = load_design(design, "new_aar")
    fr = frame_terms(_inputs(), p)
    x = x0_of(p, V) + 1e-3
    t0 = time.perf_counter()
    for _ in range(n):
        derivatives_prepared(x, fr, p)
    t1 = time.perf_counter()
    aff = affine_step(fr, p)
    for _ in range(n):
        aff.derivative(x)
    t2 = time.perf_counter()
    return (t1 - t0) / n, (t2 - t1) / n


def _configured_slave(design: str, jit_env: str) -> VehicleSlave:
    os.environ["RAILCOSIM_JIT"] = jit_env
    s = VehicleSlave(instance_name=f"bench-{jit_env}")
    s.v["truck_design"][...] = design
    s.v["speed"][...] = V
    s.v["h_sub"][...] = H_SUB
    s.configure()
    return s


def bench_slave(design: str, jit_env: str, t_sim: float = 1.0) -> tuple[float, float, float]:
    """The slave in process: (first step [s], vehicle cost per step [s], wall per
    simulated second with the stand-in [s])."""
    p = load_design(design, "new_aar")
    track = A.RampSpiral(phi_c=A.balance_cant(V, 175.26))
    contact = A.LinearContact()
    s = _configured_slave(design, jit_env)
    v = s.v
    t0 = time.perf_counter()
    s.step(0.0, H)  # the kernels' first call: compiled, or loaded from the disk cache
    s.update_outputs()
    first = time.perf_counter() - t0
    s = _configured_slave(design, jit_env)
    n = int(round(t_sim / H))
    x = np.zeros(34)
    own = 0.0
    t_start = time.perf_counter()
    for k in range(n):
        c0 = time.perf_counter()
        s.update_outputs()
        x[:] = s.x  # what a master reads (the state outputs)
        c1 = time.perf_counter()
        kap, dkap, ph, dph = track.at(station_positions(p, V * k * H))
        Fy, Mz, Ts, J = contact.forces(x, kap[0:4], p, V)
        for name, val in (("Fy_ws", Fy), ("Mz_ws", Mz), ("Tspin_ws", Ts),
                          ("dFy_dvy_ws", J[0]), ("dMz_ddpsi_ws", J[1]),
                          ("dTspin_domega_ws", J[2]), ("kappa", kap), ("dkappa_ds", dkap),
                          ("phi_se", ph), ("dphi_se_ds", dph)):
            v[name][...] = val
        c2 = time.perf_counter()
        s.step(k * H, H)
        own += (c1 - c0) + (time.perf_counter() - c2)
    wall = time.perf_counter() - t_start
    return first, own / n, wall / t_sim


def bench_fmu(design: str, t_sim: float = 1.0, path: Path | None = None,
              jit_env: str = "1") -> tuple[float, float]:
    """(first doStep with its exchange [s], wall per simulated second after it [s])."""
    from railcosim.fmus.buildtools.fmu_build import build_fmu
    from railcosim.fmus.buildtools.registry import spec
    from railcosim.orchestrator.cosim.fmu_instance import FmuInstance

    if path is None:
        path = Path("build/fmus/Vehicle.fmu")
        if not path.is_file():
            path = build_fmu(spec("Vehicle"), path.parent)
    p = load_design(design, "new_aar")
    track = A.RampSpiral(phi_c=A.balance_cant(V, 175.26))
    contact = A.LinearContact()
    os.environ["RAILCOSIM_JIT"] = jit_env  # read by the slave at initialisation
    with FmuInstance(path, "bench") as inst:
        inst.setup({"truck_design": design, "speed": V, "h_sub": H_SUB})
        n = int(round(t_sim / H))
        x = np.zeros(34)
        t0 = time.perf_counter()
        first = 0.0
        for k in range(n):
            s = inst.get("s_station")
            for i, name in ((0, "y_ws"), (4, "psi_ws"), (15, "vy_ws"), (19, "dpsi_ws"),
                            (30, "omega_ws")):
                x[i:i + 4] = inst.get(name)
            inst.get("Q_L")
            inst.get("Q_R")
            kap, dkap, ph, dph = track.at(s)
            Fy, Mz, Ts, J = contact.forces(x, kap[0:4], p, V)
            for name, val in (("Fy_ws", Fy), ("Mz_ws", Mz), ("Tspin_ws", Ts),
                              ("dFy_dvy_ws", J[0]), ("dMz_ddpsi_ws", J[1]),
                              ("dTspin_domega_ws", J[2]), ("kappa", kap),
                              ("dkappa_ds", dkap), ("phi_se", ph), ("dphi_se_ds", dph)):
                inst.set(name, val)
            inst.do_step(k * H, H)
            if k == 0:  # the kernels' first call (the FMU's own copy) is not in the figure
                first = time.perf_counter() - t0
                t0 = time.perf_counter()
        return first, (time.perf_counter() - t0) / ((n - 1) * H)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--design", default="forced_steered")
    ap.add_argument("--no-fmu", action="store_true")
    ap.add_argument("--fmu", type=Path, default=None,
                    help="Vehicle.fmu to run (default build/fmus/Vehicle.fmu)")
    args = ap.parse_args()
    jit_before = os.environ.get("RAILCOSIM_JIT")
    ev, ev_aff = bench_eval(args.design)
    print(f"derivative evaluation: element rows {ev * 1e6:.1f} us, affine form of the step "
          f"{ev_aff * 1e6:.1f} us (numpy)")
    print(f"vehicle model alone, numpy functions (vehicle_standalone.run, h = {H * 1e3:g} ms, "
          f"h_sub = {H_SUB * 1e3:g} ms): {bench_model(args.design):.3f} s wall per simulated s")
    slave = {name: bench_slave(args.design, env) for name, env in PATHS}
    print(f"kernels' first step (compile, or load from numba's disk cache): "
          f"{slave['kernels'][0]:.2f} s (not in the figures below)")
    print(f"{'':48s}{'numpy':>10s}{'kernels':>10s}")
    print(f"{'Vehicle slave: step + outputs per step [us]':48s}"
          + "".join(f"{slave[n][1] * 1e6:10.1f}" for n, _ in PATHS))
    print(f"{'slave + stand-in: wall per simulated s [s]':48s}"
          + "".join(f"{slave[n][2]:10.3f}" for n, _ in PATHS))
    if not args.no_fmu:
        fmu = {name: bench_fmu(args.design, path=args.fmu, jit_env=env) for name, env in PATHS}
        print(f"{'Vehicle.fmu via fmpy: wall per simulated s [s]':48s}"
              + "".join(f"{fmu[n][1]:10.3f}" for n, _ in PATHS))
        print(f"{'Vehicle.fmu: first doStep (not in the above) [s]':48s}"
              + "".join(f"{fmu[n][0]:10.3f}" for n, _ in PATHS))
    if jit_before is None:
        os.environ.pop("RAILCOSIM_JIT", None)
    else:
        os.environ["RAILCOSIM_JIT"] = jit_before


if __name__ == "__main__":
    main()
