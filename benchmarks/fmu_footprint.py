"""What an FMU packs and what loading it costs: archive size, packed Python modules, import time.

Run: ``.venv/bin/python benchmarks/fmu_footprint.py A.fmu [B.fmu ...]``, e.g. a
WheelRail.fmu of an older build beside ``build/fmus/WheelRail.fmu``, so both are
measured in one session (docs/interfaces.md, "What an FMU packs"). For each FMU:
the archive size, the Python files of its runtime package (count, bytes, names),
its data bytes; then, in fresh interpreters and alternating between the FMUs,
the wall time of importing the entry module (the slave and everything it
imports, as a host's first instantiation does; median and best of
``--repeats``), the third-party top-level packages that import loaded (and
those beyond what numpy, numba and pythonfmu load themselves), and
whether the FMU instantiates and steps where scipy and matplotlib cannot be
imported (``RAILCOSIM_JIT=0``, default parameters). The per-user kernel cache
is a temporary folder, filled by one untimed import first.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

#: child: import the entry module, report the time and the third-party packages loaded
_IMPORT = r'''
import json, sys, time
sys.path.insert(0, sys.argv[1])
entry = sys.argv[2]
stdlib = set(sys.stdlib_module_names)
t0 = time.perf_counter()
__import__(entry)
dt = time.perf_counter() - t0
top = sorted({m.split(".")[0] for m in sys.modules} - stdlib - {entry}
             - {m for m in sys.modules if m.startswith("railcosim_")})
own = sorted(m.split(".", 1)[1] for m in sys.modules if m.startswith("railcosim_") and "." in m)
print(json.dumps({"seconds": dt, "packages": [t for t in top if not t.startswith("_")],
                  "n_modules": len(sys.modules), "own": own}))
'''

#: fmpy runs the FMU for 10 steps where scipy and matplotlib cannot be imported
NO_SCIPY_HOST = Path(__file__).resolve().parents[1] / "tests" / "host" / "no_scipy_host.py"


def contents(fmu: Path) -> dict:
    with zipfile.ZipFile(fmu) as z:
        infos = z.infolist()
    pkg = next(i.filename.split("/")[1] for i in infos
               if i.filename.startswith("resources/railcosim_") and i.filename.count("/") == 2)
    mine = [i for i in infos if i.filename.startswith(f"resources/{pkg}/")]
    py = [i for i in mine if i.filename.endswith(".py")]
    return {"size": fmu.stat().st_size, "package": pkg, "py_files": len(py),
            "py_bytes": sum(i.file_size for i in py),
            "data_bytes": sum(i.file_size for i in mine if not i.filename.endswith(".py")),
            "modules": sorted(i.filename.split("/", 2)[2] for i in py)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fmus", nargs="+", type=Path)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    args.fmus = [f.resolve() for f in args.fmus]
    with tempfile.TemporaryDirectory(prefix="railcosim_footprint_") as tmp:
        env = dict(os.environ, RAILCOSIM_JIT="0", RAILCOSIM_CACHE_DIR=str(Path(tmp) / "cache"))
        info, times, loaded = {}, {}, {}
        for k, fmu in enumerate(args.fmus):
            info[fmu] = contents(fmu)
            unpacked = Path(tmp) / f"u{k}"
            with zipfile.ZipFile(fmu) as z:
                z.extractall(unpacked)
                entry = z.read("resources/slavemodule.txt").decode().strip()
            info[fmu]["entry"], info[fmu]["resources"] = entry, str(unpacked / "resources")
            times[fmu] = []
        for r in range(args.repeats + 1):  # round 0 fills the kernel cache, untimed
            for fmu in args.fmus if r % 2 else reversed(args.fmus):
                out = subprocess.run([sys.executable, "-c", _IMPORT, info[fmu]["resources"],
                                      info[fmu]["entry"]], capture_output=True, text=True,
                                     env=env, check=True, cwd=tmp)
                res = json.loads(out.stdout)
                if r:
                    times[fmu].append(res["seconds"])
                loaded[fmu] = res
        # what the run-time libraries bring themselves (numba imports scipy when present)
        base = subprocess.run([sys.executable, "-c", "import json, sys, numpy, numba, pythonfmu."
                               "fmi2slave; print(json.dumps(sorted({m.split('.')[0] for m in "
                               "sys.modules})))"], capture_output=True, text=True, env=env,
                              check=True, cwd=tmp)
        libraries = set(json.loads(base.stdout))
        for fmu in args.fmus:
            proc = subprocess.run([sys.executable, str(NO_SCIPY_HOST), str(fmu)],
                                  capture_output=True, text=True, env=env, cwd=tmp)
            c = info[fmu]
            print(f"== {fmu}")
            print(f"archive {c['size']} bytes; package {c['package']}: {c['py_files']} Python "
                  f"files, {c['py_bytes']} bytes; data {c['data_bytes']} bytes")
            print("modules: " + " ".join(c["modules"]))
            print(f"import of the entry module: median {statistics.median(times[fmu]):.3f} s, "
                  f"best {min(times[fmu]):.3f} s ({args.repeats} fresh interpreters)")
            res = loaded[fmu]
            print(f"that import loads {res['n_modules']} modules, {len(res['own'])} of the "
                  f"FMU's: {' '.join(res['own'])}")
            print("third-party packages among them: " + ", ".join(res["packages"])
                  + "; beyond what numpy, numba and pythonfmu import themselves: "
                  + (", ".join(sorted(set(res["packages"]) - libraries)) or "none"))
            print("runs with scipy and matplotlib refused: "
                  + ("yes" if proc.returncode == 0 else "NO: " + proc.stderr.strip()[-300:]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
