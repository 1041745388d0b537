"""A plain Python host: one FMU through fmpy, its defaults, STEPS steps of 1 ms, normal exit.

    python fmpy_host.py FMU UNPACK_DIR STEPS

Prints ``LOG <status> <message>`` for every FMU log message, ``done`` and the
libpython files mapped into the process (``libpython mapped: [...]``, from
/proc/self/maps) at the end; returns 0. The process ends by the interpreter's normal teardown (no
``os._exit``), which is what the crash counter (benchmarks/crash_counter.py)
watches. Used by tests/fmu/test_runtime.py as a second host beside the C one.
"""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path


def main(fmu: str, unpack_dir: str, steps: int) -> int:
    from fmpy import fmi2, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(unpack_dir)

    def log(_env, _name, status, _category, message):
        print(f"LOG {status} {message.decode(errors='replace')}", flush=True)

    cb = fmi2.fmi2CallbackFunctions()
    cb.logger = fmi2.fmi2CallbackLoggerTYPE(log)
    cb.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
    cb.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unpack_dir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    slave.instantiate(loggingOn=True, callbacks=cb)
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    for k in range(steps):
        slave.doStep(k * 1e-3, 1e-3)
    slave.terminate()
    slave.freeInstance()
    print("done", flush=True)
    with open("/proc/self/maps", encoding="utf-8") as maps:
        mapped = sorted({line.split()[-1] for line in maps if "libpython" in line})
    print(f"libpython mapped: {mapped}", flush=True)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        raise SystemExit(2)
    Path(sys.argv[2]).mkdir(parents=True, exist_ok=True)
    raise SystemExit(main(sys.argv[1], sys.argv[2], int(sys.argv[3])))
