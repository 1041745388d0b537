"""The demo under every host: results against railcosim's master, and exit codes over N runs.

    .venv/bin/python benchmarks/host_matrix.py [--t-end 10.75] [--hosts ...]
    .venv/bin/python benchmarks/host_matrix.py --runs 10 --t-end 0.2     # exit codes

Hosts (docs/interfaces.md, "Host matrix"):

``master``          railcosim's master (``run_scenario``, rollback at mode switches);
``libcosim``        libcosim's fixed-step master on the exported SSP (``--engine libcosim``);
``fmpy-container``  ``railcosim export-fmu`` under ``fmpy simulate`` (a fresh interpreter),
                    output interval = the container's step (0.5 ms);
``ecos``            ecospy 0.7.2 on the exported SSP, plain ``init()``;
``ecos-named``      the same with ``init(parameter_set=<scenario name>)``;
``fmucontainer``    fmu-manipulation-toolbox's container, from the JSON description of
                    tests/host/fmucontainer_host.py, under ``fmpy simulate``.

Each record (every step) is summarised by the same code as a railcosim run
(``libcosim_cosim.as_result``). With ``--runs N`` each host runs N times in a new
process (``t_end`` as given) and only the exit codes are printed, also for
``ecos-cli`` (the ``ecos`` program, C++, on the SSP; its CSV record must be finite,
else exit 5 is counted), ``ecos-proxy`` (the same with every FMU in its own
``proxyfmu`` process, without the CSV record: ecos 0.7.2's parent crashes decoding a
proxied step's reply while it writes one, docs/interfaces.md, "Host matrix") and
``fmpy-single`` (tests/host/fmpy_host.py: each FMU alone in fmpy, per run one exit code
per FMU). The ``ecos`` program gets no ``LD_PRELOAD`` and no ``PYTHONPATH`` when the
FMUs load libpython themselves (tests/host/host_setup.py, ``preload_env``).
The C host is counted by benchmarks/crash_counter.py.
"""

from __future__ import annotations

import argparse
import csv
import re
import subprocess
import sys
import tempfile
import time
import zipfile
from collections import Counter
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
HOST_DIR = REPO / "tests" / "host"
SCENARIO = REPO / "scenarios/paper/conventional_new_aar.toml"
SUMMARY_ROWS = (("wheelrail", "Y_L"), ("wheelrail", "Y_R"), ("wheelrail", "W_L"),
                ("wheelrail", "W_R"), ("wheelrail", "mode"), ("vehicle", "y_ws"),
                ("vehicle", "psi_ws"))
HOSTS = ("master", "libcosim", "fmpy-container", "ecos", "ecos-named", "fmucontainer")
#: hosts counted by ``--runs`` only (no record read back)
EXIT_ONLY = ("ecos-cli", "ecos-proxy", "fmpy-single")
STEP_S = 0.5e-3


def _columns() -> list[tuple[str, str, int]]:
    return [(role, row, i) for role, row in SUMMARY_ROWS for i in range(4)]


def _read_csv(path: Path, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    t = data[:, head.index("time")]
    return t, np.column_stack([data[:, head.index(n)] for n in names])


def _fmpy_simulate(fmu: Path, t_end: float, out_csv: Path, names: list[str]) -> float:
    cmd = [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())",
           "simulate", str(fmu), "--stop-time", repr(t_end), "--output-interval",
           repr(STEP_S), "--output-file", str(out_csv), "--output-variables", *names]
    wall0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"fmpy simulate {fmu.name} exit {proc.returncode}: "
                           f"{proc.stderr[-1500:]}")
    return time.perf_counter() - wall0


def run_host(host: str, sc, work: Path, step_s: float = STEP_S):
    """``(Result, wall time)`` of ``host`` on scenario ``sc`` (module docstring);
    ``step_s``: the ecos hosts' fixed step (the containers' is 0.5 ms)."""
    from railcosim.orchestrator.engines.base import PEAK_ROWS
    from railcosim.orchestrator.engines.libcosim_cosim import as_result
    from railcosim.orchestrator.exchange.ssp import export_ssp, parameter_set_name
    from railcosim.orchestrator.study.runner import build_system, run_scenario

    wall0 = time.perf_counter()
    if host == "master":
        return run_scenario(sc), time.perf_counter() - wall0
    if host == "libcosim":
        return run_scenario(sc, engine="libcosim"), time.perf_counter() - wall0
    step = STEP_S
    columns = _columns()
    names = [f"{role}.{row}[{i + 1}]" for role, row, i in columns]
    system = build_system(sc)
    if host == "fmpy-container":
        from railcosim.orchestrator.exchange.container_export import export_container

        fmu = export_container(sc, work / "system.fmu")
        wall = _fmpy_simulate(fmu, sc.t_end_s, work / "container.csv", names)
        t, values = _read_csv(work / "container.csv", names)
        t, values = t[1:], values[1:]  # as the other fixed-step records: from the first step
    elif host in ("ecos", "ecos-named"):
        ssp = export_ssp(sc, system, work / "system.ssp")
        rec = [f"{role}::{row}[{i + 1}]" + ("::int" if row == "mode" else "")
               for role, row, i in columns]
        extra = ["--parameter-set", parameter_set_name(sc)] if host == "ecos-named" else []
        cmd = [sys.executable, str(HOST_DIR / "ecos_host.py"), str(ssp), str(work / "e.npz"),
               "--t-end", repr(sc.t_end_s), "--step", repr(step_s), *extra, "--record", *rec]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"ecos exit {proc.returncode}: {proc.stderr[-1500:]}")
        wall = time.perf_counter() - wall0
        d = np.load(work / "e.npz")
        t, values = d["t"], d["values"]
        step = step_s
    elif host == "fmucontainer":
        sys.path.insert(0, str(HOST_DIR))
        import fmucontainer_host

        ssp = export_ssp(sc, system, work / "system.ssp")
        desc = fmucontainer_host.description(ssp, work / "fmt", names, STEP_S)
        subprocess.run([str(Path(sys.executable).parent / "fmucontainer"), "-container",
                        f"{desc.name}:{STEP_S}", "-fmu-directory", str(desc.parent)],
                       check=True, capture_output=True, text=True)
        exposed = [fmucontainer_host.exposed_name(n) for n in names]
        wall = _fmpy_simulate(desc.parent / "system.fmu", sc.t_end_s, work / "fmt.csv", exposed)
        t, values = _read_csv(work / "fmt.csv", exposed)
        t, values = t[1:], values[1:]
    else:
        raise KeyError(host)
    out = {"t": t, "values": values, "steps": int(round(t[-1] / step)),
           "wall_time_s": wall, "error": "", "step_s": step}
    return as_result(sc, system, out, columns, peak_rows=PEAK_ROWS), time.perf_counter() - wall0


def _exit_only(host: str, t_end: float) -> list[subprocess.CompletedProcess]:
    """One run of an :data:`EXIT_ONLY` host: ``ecos-cli``, the ``ecos`` program on the
    exported SSP (libpython preloaded only while the FMUs cannot load it themselves),
    ``ecos-proxy`` the same through ``proxyfmu`` (:func:`_proxied`);
    ``fmpy-single``, tests/host/fmpy_host.py on each FMU alone (its defaults, 100 steps)."""
    sys.path.insert(0, str(HOST_DIR))
    import host_setup

    from railcosim.orchestrator.exchange.ssp import export_ssp, parameter_set_name
    from railcosim.orchestrator.study.runner import build_system
    from railcosim.orchestrator.study.scenario import load_scenario

    sc = load_scenario(SCENARIO, {"run.t_end": f'"{t_end} s"'})
    system = build_system(sc)
    fmus = [Path(c.path) for c in system.components.values()]
    with tempfile.TemporaryDirectory() as tmp:
        if host == "fmpy-single":
            return [subprocess.run([sys.executable, str(HOST_DIR / "fmpy_host.py"), str(f),
                                    str(Path(tmp) / f.stem), "100"], capture_output=True,
                                   text=True) for f in fmus]
        ssp = export_ssp(sc, system, Path(tmp) / "demo.ssp")
        if host == "ecos-proxy":
            ssp = _proxied(ssp)
        host_setup.ecos_ready()
        exe = host_setup.ecos_binaries()["ecos"]
        csv_out = ["--noCsv"] if host == "ecos-proxy" else []
        proc = subprocess.run([str(exe), "simulate", "--path", str(ssp), "--stepSize",
                               repr(STEP_S), "--stopTime", repr(t_end), "--parameterSet",
                               parameter_set_name(sc), *csv_out], capture_output=True,
                              text=True, cwd=tmp, env=host_setup.preload_env(fmus))
        if proc.returncode == 0 and not csv_out and not _csv_finite(Path(tmp) / "demo.csv"):
            proc.returncode = 5  # as the C host: exit 0 with a non-finite output
            proc.stderr += "\na recorded output is not finite (ecos's demo.csv)"
        return [proc]


def _proxied(ssp: Path) -> Path:
    """A copy of ``ssp`` whose components run out of process in ecos's ``proxyfmu``
    (each component's ``source`` prefixed with ``proxyfmu://localhost?file=``)."""
    out = ssp.with_name(ssp.stem + "_proxy.ssp")
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "SystemStructure.ssd":
                data = re.sub(rb'(<ssd:Component [^>]*source=")([^"]+\.fmu")',
                              rb"\1proxyfmu://localhost?file=\2", data)
            dst.writestr(name, data)
    return out


def _csv_finite(path: Path) -> bool:
    """Every Real and Integer column of ecos's CSV record is finite (and there is a
    row); String and Boolean columns are not numbers."""
    with path.open() as fh:
        head, *rows = list(csv.reader(fh))
    cols = [i for i, h in enumerate(head) if h.strip().endswith(("[REAL]", "[INT]"))]
    return bool(rows and cols) and all(np.isfinite(float(r[i])) for r in rows for i in cols)


def _exit_codes(hosts: list[str], runs: int, t_end: float) -> None:
    """Each host ``runs`` times in a new process; prints the exit codes."""
    for host in hosts:
        codes: Counter[int] = Counter()
        for _ in range(runs):
            if host in EXIT_ONLY:
                for proc in _exit_only(host, t_end):
                    codes[proc.returncode] += 1
                    if proc.returncode != 0:
                        print(f"  {host}: exit {proc.returncode}: {proc.stderr.strip()[-300:]}")
                continue
            code = (f"import sys; sys.path.insert(0, {str(REPO / 'benchmarks')!r}); "
                    "import host_matrix as m; from pathlib import Path; import tempfile; "
                    "from railcosim.orchestrator.study.scenario import load_scenario; "
                    f"sc = load_scenario(m.SCENARIO, {{'run.t_end': '\"{t_end} s\"'}}); "
                    "d = tempfile.mkdtemp(); "
                    f"r, w = m.run_host({host!r}, sc, Path(d)); "
                    "print(r.summary['leading_outer_wheel']['lateral_force_peak_N'])")
            proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
            codes[proc.returncode] += 1
            if proc.returncode != 0:
                print(f"  {host}: exit {proc.returncode}: {proc.stderr.strip()[-300:]}")
        print(f"{host:16s} exit codes over {runs} runs (t_end {t_end} s): {dict(codes)}",
              flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--hosts", nargs="*", default=None, choices=HOSTS + EXIT_ONLY)
    ap.add_argument("--runs", type=int, default=0, help="count exit codes over N runs")
    ap.add_argument("--step", type=float, default=STEP_S, help="ecos's fixed step [s]")
    args = ap.parse_args()
    from railcosim.orchestrator.study.scenario import load_scenario

    if args.runs:
        _exit_codes(args.hosts or list(HOSTS + EXIT_ONLY), args.runs, args.t_end or 0.2)
        return
    args.hosts = [h for h in (args.hosts or HOSTS) if h not in EXIT_ONLY]
    overrides = {} if args.t_end is None else {"run.t_end": f'"{args.t_end} s"'}
    sc = load_scenario(SCENARIO, overrides)
    ref = None
    print(f"{sc.name}, t_end = {sc.t_end_s:g} s: leading outer wheel lateral force; "
          "first two-point contact of wheelsets 1-4", flush=True)
    for host in args.hosts:
        with tempfile.TemporaryDirectory() as tmp:
            res, wall = run_host(host, sc, Path(tmp), args.step)
        lo = res.summary["leading_outer_wheel"]
        first = [ws["first_two_point_time_s"] for ws in res.summary["wheelsets"]]
        if ref is None:
            ref = (lo, first)
        cells = []
        for key, unit in (("lateral_force_steady_N", "N"), ("lateral_force_peak_N", "N"),
                          ("work_steady_J_per_m", "J/m"), ("work_peak_J_per_m", "J/m")):
            v, r = lo[key], ref[0][key]
            cells.append(f"{v:.6g} {unit} ({100 * (v / r - 1):+.4f} %)" if v and r else "n/a")
        dt = [f"{1e3 * (a - b):+.2f}" if a is not None and b is not None else "n/a"
              for a, b in zip(first, ref[1], strict=True)]
        print(f"{host:16s} steady {cells[0]:28s} peak {cells[1]:28s} work steady "
              f"{cells[2]:30s} work peak {cells[3]:30s} first two-point "
              f"{[round(x, 5) if x is not None else None for x in first]} "
              f"(ms vs first host: {', '.join(dt)})  wall {wall:.1f} s", flush=True)


if __name__ == "__main__":
    main()
