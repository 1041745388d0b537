"""Per-call cost of the runtime's data path against its Python path, side by side.

For each built FMU, two instances in one process through fmpy's C-level functions
(preallocated ctypes arrays, as the master's ValueBlock calls them): one on the
memory path (the default), one with ``RAILCOSIM_FMU_DATA_PATH=python`` (the path
pythonfmu's binary and the runtime before it take). Times per call of
``fmi2SetReal`` (every Real input), ``fmi2GetReal`` (every Real output, fresh),
``fmi2GetFMUstate`` + ``fmi2FreeFMUstate`` and ``fmi2SetFMUstate``, and their
ratio, each through fmpy's checked wrapper and through the bare ctypes function
(docs/interfaces.md, "The runtime's data path").

    .venv/bin/python benchmarks/bench_data_path.py [--fmus build/fmus] [--calls 2000]
"""

from __future__ import annotations

import argparse
import ctypes
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _instance(fmu: Path, unpack: Path, path: str):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    os.environ["RAILCOSIM_FMU_DATA_PATH"] = path
    inst = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(unpack)),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName=path)
    inst.instantiate()
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    ins = [v.valueReference for v in md.modelVariables
           if v.causality == "input" and v.type == "Real"]
    outs = [v.valueReference for v in md.modelVariables
            if v.causality == "output" and v.type == "Real"]
    return inst, ins, outs


def _per_call(fn, calls: int) -> float:
    t0 = time.perf_counter()
    for _ in range(calls):
        fn()
    return (time.perf_counter() - t0) / calls


def _time_calls(lib, c, ins: list[int], outs: list[int], calls: int) -> dict[str, float]:
    """Seconds per call through ``lib`` (fmpy's FMU2Slave, or its ctypes library)."""
    from fmpy.fmi2 import fmi2FMUstate

    vr_in = (ctypes.c_uint * len(ins))(*ins)
    vr_out = (ctypes.c_uint * len(outs))(*outs)
    values_in = (ctypes.c_double * len(ins))()
    lib.fmi2GetReal(c, vr_in, len(ins), values_in)  # the start values, set back below
    values_out = (ctypes.c_double * len(outs))()
    lib.fmi2GetReal(c, vr_out, len(outs), values_out)
    state, kept = fmi2FMUstate(), fmi2FMUstate()
    lib.fmi2GetFMUstate(c, ctypes.byref(kept))

    def save() -> None:
        lib.fmi2GetFMUstate(c, ctypes.byref(state))
        lib.fmi2FreeFMUstate(c, ctypes.byref(state))

    out = {
        "fmi2SetReal": _per_call(lambda: lib.fmi2SetReal(c, vr_in, len(ins), values_in), calls),
        "fmi2GetReal": _per_call(lambda: lib.fmi2GetReal(c, vr_out, len(outs), values_out),
                                 calls),
        "fmi2Get+FreeFMUstate": _per_call(save, calls),
        "fmi2SetFMUstate": _per_call(lambda: lib.fmi2SetFMUstate(c, kept), calls),
    }
    lib.fmi2FreeFMUstate(c, ctypes.byref(kept))
    return out


def measure(fmu: Path, calls: int) -> dict[str, dict[str, float]]:
    """Seconds per call of each function on each path, through fmpy and ctypes."""
    out: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for path in ("memory", "python"):
            inst, ins, outs = _instance(fmu, Path(tmp) / path, path)
            out[f"{path}, fmpy"] = _time_calls(inst, inst.component, ins, outs, calls)
            # the library's functions without fmpy's checking wrapper
            out[f"{path}, ctypes"] = _time_calls(inst.dll, inst.component, ins, outs, calls)
            inst.terminate()
            inst.freeInstance()
    os.environ.pop("RAILCOSIM_FMU_DATA_PATH", None)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmus", type=Path, default=ROOT / "build" / "fmus")
    ap.add_argument("--calls", type=int, default=2000)
    args = ap.parse_args(argv)
    print("us per call; fmpy: through FMU2Slave's checked wrapper (as the master calls), "
          "ctypes: the library's function alone")
    print(f"{'FMU':15s} {'call':22s} {'memory, fmpy':>12s} {'python, fmpy':>12s} {'ratio':>6s}"
          f" {'memory, ctypes':>14s} {'python, ctypes':>14s} {'ratio':>6s}")
    for name in ("Track", "TrackIrregular", "WheelRail", "Vehicle"):
        fmu = args.fmus / f"{name}.fmu"
        if not fmu.is_file():
            print(f"{name}: {fmu} missing (run `railcosim build`)", file=sys.stderr)
            continue
        res = measure(fmu, args.calls)
        for call in res["memory, fmpy"]:
            row = [1e6 * res[k][call] for k in ("memory, fmpy", "python, fmpy",
                                                 "memory, ctypes", "python, ctypes")]
            print(f"{name:15s} {call:22s} {row[0]:12.2f} {row[1]:12.2f} {row[0] / row[1]:6.3f}"
                  f" {row[2]:14.2f} {row[3]:14.2f} {row[2] / row[3]:6.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
