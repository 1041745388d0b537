"""A pythonfmu slave that raises on purpose (tests/fmu/test_runtime.py).

Plain ``Fmi2Slave`` (not the project's guarded base), so its exceptions reach the
FMU runtime: while instantiating when ``RAILCOSIM_TEST_RAISE=init``, in
``set_real`` for an ``x`` above 1, in ``do_step`` at ``x == 0.5``.
"""

import os

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class RaisingSlave(Fmi2Slave):
    """y = 2 x, with three ways to fail."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        if os.environ.get("RAILCOSIM_TEST_RAISE") == "init":
            raise RuntimeError("raised while instantiating (test)")
        self.x = 0.0
        self.y = 0.0
        self.register_variable(Real("x", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def set_real(self, vrs, values):
        for value in values:
            if value > 1.0:
                raise ValueError(f"x = {value!r} is above 1 (test)")
        super().set_real(vrs, values)

    def do_step(self, current_time, step_size):
        if self.x == 0.5:
            raise ZeroDivisionError("step raised at x = 0.5 (test)")
        self.y = 2.0 * self.x
        return True
