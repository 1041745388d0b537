"""Run an SSP package under ecos (ecospy 0.7.2) and record outputs at every step.

    python tests/host/ecos_host.py SYSTEM.ssp OUT.npz --t-end 10.75 \
        --record wheelrail::Y_R[1] wheelrail::mode[1] ... [--parameter-set NAME]

Imports nothing from railcosim: ecos builds the system from the SSP alone
(``EcosSimulation(step_size, ssp_path=...)``), ``init()`` (with
``parameter_set`` only when ``--parameter-set`` is given), then steps at the
fixed step and reads each recorded variable (``instance::variable``; an
``Integer`` one with ``::int`` appended) after every step. ``OUT.npz`` holds
``t``, ``values`` (one column per recorded variable), ``names`` and the wall time
of the stepping. Exit code 0, or 1 with the exception on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("ssp")
    ap.add_argument("out")
    ap.add_argument("--t-end", type=float, required=True)
    ap.add_argument("--step", type=float, default=0.5e-3)
    ap.add_argument("--parameter-set", default=None)
    ap.add_argument("--record", nargs="*", default=[])
    args = ap.parse_args(argv)
    from ecospy import EcosSimulation

    names = [r.removesuffix("::int") for r in args.record]
    integer = [r.endswith("::int") for r in args.record]
    n = int(round(args.t_end / args.step))
    t = np.empty(n)
    values = np.empty((n, len(names)))
    with EcosSimulation(step_size=args.step, ssp_path=args.ssp) as sim:
        sim.init(parameter_set=args.parameter_set)
        wall0 = time.perf_counter()
        for k in range(n):
            t[k] = sim.step()
            for j, (name, is_int) in enumerate(zip(names, integer, strict=True)):
                values[k, j] = sim.get_integer(name) if is_int else sim.get_real(name)
        wall = time.perf_counter() - wall0
        sim.terminate()
    np.savez(args.out, t=t, values=values, names=np.array(names), wall_time_s=wall)
    return 0


if __name__ == "__main__":
    sys.exit(main())
