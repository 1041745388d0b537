"""Cost of one full contact evaluation for 4 wheelsets (WheelRail model, model.md §2.5).

Run: ``.venv/bin/python benchmarks/bench_contact.py``. Prints the median and the
best of several repeats of :func:`evaluate_contact` (input checks, geometry
interpolation at 8 wheels, Hertz/Kalker coefficients, creepages, the normal-force
fixed point with saturation, two-point solve, resultants and indices) for the
two built-in profile pairs, with one wheelset in two-point contact for new AAR;
then the same evaluation through the compiled kernel (``contact_kernels.py``,
what WheelRail.fmu runs when numba is available), in the same process, with the
ratio, and the kernel's first-call time (compilation or loading numba's cache);
last the compiled kernel with ``creep_law = "fastsim"`` and its ratio to the cubic law.
"""

from __future__ import annotations

import statistics
import time
import timeit

import numpy as np

from railcosim.fmus.wheelrail.compiled_contact import CompiledContact, kinematics_array
from railcosim.fmus.wheelrail.contact_procedure import Kinematics, evaluate_contact
from railcosim.fmus.wheelrail.geometry_table import RuntimeTable
from railcosim.fmus.wheelrail.normal_problem import ContactParams
from railcosim.fmus.wheelrail.preprocessing.prebuild import builtin_table

V, R0, Q, K, C = 13.716, 0.3556, 40e3, 1.459e8, 1.459e5


def kinematics(y_lead: float) -> Kinematics:
    n = 4
    return Kinematics(
        V=np.full(n, V), y=np.array([y_lead, 0.004, 0.006, 0.003]),
        vy=np.array([0.01, 0.0, -0.01, 0.0]), psi=np.array([0.006, 0.002, 0.004, -0.001]),
        dpsi=np.zeros(n), omega=np.full(n, V / R0), Q_L=np.full(n, 0.9 * Q),
        Q_R=np.full(n, 1.1 * Q), y_rail_L=np.array([3e-4, 0, 0, 0]), y_rail_R=np.zeros(n),
        v_rail_L=np.zeros(n), v_rail_R=np.zeros(n), k_rail_L=np.full(n, K),
        k_rail_R=np.full(n, K), c_rail_L=np.full(n, C), c_rail_R=np.full(n, C),
        kappa=np.full(n, 1 / 175.26))


def main(number: int = 2000, repeat: int = 7) -> None:
    for pair, y_lead in (("new_aar", 0.0086), ("heumann", 0.010)):
        rt = RuntimeTable.from_table(builtin_table(pair))
        kin = kinematics(y_lead)
        params = ContactParams(mu=0.3)
        res = evaluate_contact(rt, params, kin, np.zeros(4, np.int64))
        modes = res.modes
        times = [t / number * 1e6 for t in timeit.repeat(
            lambda rt=rt, kin=kin, modes=modes, p=params: evaluate_contact(rt, p, kin, modes),
            number=number, repeat=repeat)]
        print(f"{pair:8s} modes {modes.tolist()}, {res.iterations} iterations: one contact "
              f"evaluation, 4 wheelsets: median {statistics.median(times):.0f} us, "
              f"best {min(times):.0f} us")
        cc = CompiledContact(rt, params, 4)
        arr = kinematics_array(kin, 4)
        t0 = time.perf_counter()
        cc.evaluate_array(arr, modes)
        first = time.perf_counter() - t0
        ctimes = [t / number * 1e6 for t in timeit.repeat(
            lambda cc=cc, arr=arr, modes=modes: cc.evaluate_array(arr, modes),
            number=number, repeat=repeat)]
        print(f"{'':8s} compiled kernel: median {statistics.median(ctimes):.1f} us, best "
              f"{min(ctimes):.1f} us (numpy/compiled = "
              f"{statistics.median(times) / statistics.median(ctimes):.0f}); first call "
              f"{first:.2f} s")
        fs = CompiledContact(rt, ContactParams(mu=0.3, creep_law="fastsim"), 4)
        fs.evaluate_array(arr, modes)
        ftimes = [t / number * 1e6 for t in timeit.repeat(
            lambda fs=fs, arr=arr, modes=modes: fs.evaluate_array(arr, modes),
            number=number, repeat=repeat)]
        print(f"{'':8s} compiled kernel, creep_law = fastsim: median "
              f"{statistics.median(ftimes):.1f} us (fastsim/kalker_cubic = "
              f"{statistics.median(ftimes) / statistics.median(ctimes):.1f})")


if __name__ == "__main__":
    main()
