"""A Python host with nothing but the standard library: an unpacked FMU through ctypes.

    python ctypes_host.py UNPACKED_DIR MODEL_IDENTIFIER GUID STEPS

Runs under any CPython (no fmpy, no numpy needed in *this* interpreter), so a
Python of another version (3.12 with a 3.11-built FMU) can be tried as a host
(docs/interfaces.md, "What a host needs"). Loads binaries/linux64/<id>.so in this
process, instantiates, does STEPS steps of 1 ms, frees. Prints ``LOG <status>
<message>`` per FMU log message. Exit codes as tests/host/fmu_host.c: 2 the library
did not load, 3 fmi2Instantiate returned NULL, 4 a call returned fmi2Error or worse.
"""

from __future__ import annotations

import ctypes
import sys
from pathlib import Path

_LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                           ctypes.c_char_p, ctypes.c_char_p)
_ALLOC = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)
_FREE = ctypes.CFUNCTYPE(None, ctypes.c_void_p)


class _Callbacks(ctypes.Structure):
    _fields_ = [("logger", _LOGGER), ("allocateMemory", _ALLOC), ("freeMemory", _FREE),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


def _log(_env, _name, status, _category, message):
    print(f"LOG {status} {message.decode(errors='replace')}", flush=True)


def main(folder: Path, identifier: str, guid: str, steps: int) -> int:
    path = folder / "binaries" / "linux64" / f"{identifier}.so"
    try:
        lib = ctypes.CDLL(str(path))
    except OSError as exc:
        print(f"ctypes_host: cannot load {path}: {exc}", file=sys.stderr)
        return 2
    libc = ctypes.CDLL(None)
    libc.calloc.restype = ctypes.c_void_p
    libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
    libc.free.argtypes = [ctypes.c_void_p]
    keep = (_LOGGER(_log), _ALLOC(libc.calloc), _FREE(libc.free))
    callbacks = _Callbacks(keep[0], keep[1], keep[2], None, None)
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                    ctypes.c_char_p, ctypes.POINTER(_Callbacks), ctypes.c_int,
                                    ctypes.c_int]
    c = lib.fmi2Instantiate(b"ctypes", 1, guid.encode(),
                            (folder / "resources").resolve().as_uri().encode(),
                            ctypes.byref(callbacks), 0, 0)
    if not c:
        print("ctypes_host: fmi2Instantiate returned NULL", file=sys.stderr)
        return 3
    comp = ctypes.c_void_p(c)
    lib.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double,
                                        ctypes.c_double, ctypes.c_int, ctypes.c_double]
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                               ctypes.c_int]
    calls = [("fmi2SetupExperiment", lambda: lib.fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0)),
             ("fmi2EnterInitializationMode", lambda: lib.fmi2EnterInitializationMode(comp)),
             ("fmi2ExitInitializationMode", lambda: lib.fmi2ExitInitializationMode(comp))]
    calls += [("fmi2DoStep", lambda k=k: lib.fmi2DoStep(comp, k * 1e-3, 1e-3, 1))
              for k in range(steps)]
    calls.append(("fmi2Terminate", lambda: lib.fmi2Terminate(comp)))
    for name, call in calls:
        status = call()
        if status >= 3:
            print(f"ctypes_host: {name} returned status {status}", file=sys.stderr)
            return 4
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    lib.fmi2FreeInstance(comp)
    print(f"ctypes_host: {steps} steps done", flush=True)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 5:
        print(__doc__, file=sys.stderr)
        raise SystemExit(2)
    raise SystemExit(main(Path(sys.argv[1]), sys.argv[2], sys.argv[3], int(sys.argv[4])))
