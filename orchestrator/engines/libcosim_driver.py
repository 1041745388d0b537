"""Drive FMUs with libcosim's own fixed-step (Jacobi) master from a JSON spec.

Needs only ``numpy`` and ``libcosimpy``: it imports nothing from railcosim, so a
host with neither the project nor fmpy can run it (docs/interfaces.md, "Other
masters: libcosim")::

    python libcosim_driver.py spec.json out.npz

The spec (written by :func:`railcosim.orchestrator.engines.libcosim_cosim.libcosim_spec`)
names value references, never variable names, so the driver needs no XML parsing:

``step_ns``, ``n_steps``, ``record_every``
    fixed communication step [ns], number of steps, record every n-th step;
``fmus``
    list of ``{"role", "path", "initial": [[type, vr, value], ...]}``; ``initial``
    holds the parameters and the value of every connected input at the start time;
``connections``
    ``[source_role, source_vr, target_role, target_vr, type]`` per scalar;
``record``
    ``[role, type, vr]`` per recorded scalar;
``ssp`` (instead of ``fmus`` and ``connections``)
    the path of an SSP package (``railcosim export-ssp``): libcosim builds the
    execution from it alone (``CosimExecution.from_ssp_file``: FMUs, parameter
    sets, connections) and initialises it itself.

With ``ssp``, libcosim's own initialisation runs: in Initialization Mode it
sets the inputs and reads the outputs of every FMU once per FMU in the system
(three Jacobi sweeps), which propagates the initial values along the
dependency chain (Vehicle -> Track -> WheelRail). With ``fmus``, the connections
are made after the first step instead, so that the first transfer is the one
railcosim's master computed (the consistent point at ``t = 0``): step
1 runs on the ``initial`` input values (the consistent point transferred by
railcosim's master), the transfer at the end of step 1 is done here with the
override manipulator (values from the observer's samples of step 1), and from step 2
on libcosim's own connections carry every value. Every step is then the Jacobi
scheme: all FMUs stepped with the inputs transferred after the previous step.

The output ``.npz`` has ``t`` [s], ``values`` (one row per record, one column per
``record`` entry), ``steps`` (steps done) and ``error`` (empty if complete).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

#: steps between two drains of the time-series observer's buffer (its size)
CHUNK = 256


def _execution(spec: dict) -> tuple:
    """libcosim's execution of ``spec``: built from its SSP package, or its FMUs added
    with their initial values; ``(execution, slave index by role, the slaves, kept
    alive for the run)``."""
    # deferred: libcosimpy, the optional package (railcosim[libcosim]) only this engine needs
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave

    index: dict[str, int] = {}
    keep = []
    if "ssp" in spec:
        ex = CosimExecution.from_ssp_file(str(spec["ssp"]), step_size=int(spec["step_ns"]))
        index = {s.name.decode(): s.index for s in ex.slave_infos()}
    else:
        ex = CosimExecution.from_step_size(step_size=int(spec["step_ns"]))
    for f in spec.get("fmus", []):
        slave = CosimLocalSlave(fmu_path=f["path"], instance_name=f["role"])
        keep.append(slave)
        idx = ex.add_local_slave(local_slave=slave)
        if idx < 0:
            raise RuntimeError(f"libcosim: cannot add {f['role']} from {f['path']}")
        index[f["role"]] = idx
        setters = {"Real": (ex.real_initial_value, float),
                   "Integer": (ex.integer_initial_value, int),
                   "Boolean": (ex.boolean_initial_value, bool),
                   "String": (ex.string_initial_value, str)}
        for typ, vr, value in f["initial"]:
            fn, conv = setters[typ]
            if not fn(idx, int(vr), conv(value)):
                raise RuntimeError(f"libcosim: {f['role']}: initial value {value!r} "
                                   f"of vr {vr} refused")
    return ex, index, keep


def run(spec: dict, should_stop=None, on_time=None, every_s: float = 0.2) -> dict:
    """Run the spec; ``should_stop()`` (optional, polled between steps) ends the run
    early with ``error`` "interrupted at t = ... s" (railcosim's Ctrl-C);
    ``on_time(t_s)`` (optional) gets libcosim's own simulation time (its execution
    status) at most every ``every_s`` wall seconds and after the last step."""
    # deferred: libcosimpy, the optional package (railcosim[libcosim]) only this engine needs
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    # deferred: libcosimpy (optional extra)
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver  # deferred: libcosimpy (optional extra)

    log_output_level(CosimLogLevel.ERROR)
    ex, index, _slaves = _execution(spec)
    from_ssp = "ssp" in spec
    manip = CosimManipulator.create_override()
    ex.add_manipulator(manipulator=manip)
    # libcosim's last-value observer reads every variable of every FMU at every step
    # (String and Boolean ones too, each a Python entry in a railcosim FMU); a
    # time-series observer reads only the variables it is told to, and its buffer
    # is drained every CHUNK steps, a few calls per column instead of per step.
    obs = CosimObserver.create_time_series(buffer_size=CHUNK)
    ex.add_observer(observer=obs)
    rec = spec["record"]
    conns = [(index[s], int(svr), index[t], int(tvr), typ)
             for s, svr, t, tvr, typ in spec.get("connections", [])]
    types = {"Real": CosimVariableType.REAL, "Integer": CosimVariableType.INTEGER}
    watched = {(index[role], typ, int(vr)) for role, typ, vr in rec}
    watched |= {(s, "Real", svr) for s, svr, _t, _tvr, typ in conns if typ == "Real"}
    for idx, typ, vr in sorted(watched):
        if not obs.start_time_series(idx, vr, types[typ]):
            raise RuntimeError(f"libcosim: cannot observe {typ} vr {vr} of slave {idx}")

    def samples(idx: int, typ: str, vr: int, first: int, count: int) -> list:
        read = obs.time_series_integer_samples if typ == "Integer" \
            else obs.time_series_real_samples
        _t, steps, values = read(idx, vr, from_step=first, sample_count=count)
        if list(steps) != list(range(first, first + count)):
            raise RuntimeError(f"libcosim: the record of vr {vr} of slave {idx} misses "
                               f"steps {first}..{first + count - 1}")
        return values

    n_steps, every = int(spec["n_steps"]), int(spec.get("record_every", 1))
    h = int(spec["step_ns"]) * 1e-9
    blocks: list[np.ndarray] = []
    drained = 0

    def drain(k: int) -> None:
        """Move the samples of steps drained+1 .. k to ``blocks`` (every-th steps)."""
        nonlocal drained
        if k <= drained:
            return
        block = np.empty((k - drained, len(rec)))
        for col, (role, typ, vr) in enumerate(rec):
            block[:, col] = samples(index[role], typ, int(vr), drained + 1, k - drained)
        steps = np.arange(drained + 1, k + 1)
        blocks.append(block[steps % every == 0])
        drained = k

    error = ""
    steps = 0
    wall0 = last_report = time.perf_counter()
    try:
        for k in range(1, n_steps + 1):
            if should_stop is not None and should_stop():
                error = f"interrupted at t = {(k - 1) * h:.6g} s"
                break
            if not ex.step(step_count=1):
                raise RuntimeError(f"libcosim: step {k} (t = {(k - 1) * h:.6f} s) failed")
            steps = k
            if on_time is not None and (k == n_steps
                                        or time.perf_counter() - last_report >= every_s):
                last_report = time.perf_counter()
                on_time(ex.status().current_time * 1e-9)
            if from_ssp:
                pass  # libcosim's own connections from the start
            elif k == 1:
                # the transfer after step 1, then libcosim's own connections
                targets: dict[int, tuple[list[int], list[float]]] = {}
                for s, svr, t, tvr, typ in conns:
                    if typ != "Real":
                        raise RuntimeError("libcosim driver: only Real connections")
                    v = samples(s, "Real", svr, 1, 1)[0]
                    targets.setdefault(t, ([], []))[0].append(tvr)
                    targets[t][1].append(v)
                for t, (vrs, vals) in targets.items():
                    manip.slave_real_values(t, vrs, vals)
                for s, svr, t, tvr, _typ in conns:
                    ex.connect_real_variables(s, svr, t, tvr)
            elif k == 2:
                for t, (vrs, _vals) in targets.items():
                    manip.reset_variables(t, CosimVariableType.REAL, vrs)
            if k % CHUNK == 0:
                drain(k)
    except RuntimeError as exc:
        error = str(exc)
    try:
        drain(steps)
    except RuntimeError as exc:
        error = error or str(exc)
    rows = np.concatenate(blocks) if blocks else np.empty((0, len(rec)))
    times = [k * h for k in range(every, drained + 1, every)]
    wall = time.perf_counter() - wall0
    return {"t": np.asarray(times), "values": rows.reshape(len(rows), len(rec)),
            "steps": steps, "error": error, "wall_time_s": wall}


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print("usage: python libcosim_driver.py spec.json out.npz", file=sys.stderr)
        return 2
    with open(argv[1], encoding="utf-8") as fh:
        spec = json.load(fh)
    out = run(spec)
    np.savez(argv[2], **out)
    print(f"libcosim: {out['steps']} steps, wall {out['wall_time_s']:.2f} s"
          + (f"; {out['error']}" if out["error"] else ""))
    return 0 if not out["error"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
