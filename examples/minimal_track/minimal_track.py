"""A straight, rigid track as a Track FMU, written directly with pythonfmu (no railcosim code).

Curvature and cant are zero everywhere; the rail stiffness and damping are parameters
echoed as outputs (the massless rails themselves are integrated by the contact FMU). Build with
``python examples/minimal_track/build.py OUT_DIR`` (adds the units that pythonfmu's
``Real`` cannot declare). docs/interfaces.md, "How to write your own Track/Vehicle FMU".
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

N_WHEELSETS, N_STATIONS = 4, 7  # stations: wheelsets 1..4, truck 1, truck 2, carbody

#: (name, causality, size) of every variable; units are in build.py (UNITS)
ROWS = (
    ("k_rail", "parameter", 1), ("c_rail", "parameter", 1),
    ("s_station", "input", N_STATIONS),
    ("kappa", "output", N_STATIONS), ("dkappa_ds", "output", N_STATIONS),
    ("phi_se", "output", N_STATIONS), ("dphi_se_ds", "output", N_STATIONS),
    ("k_rail_L", "output", N_WHEELSETS), ("k_rail_R", "output", N_WHEELSETS),
    ("c_rail_L", "output", N_WHEELSETS), ("c_rail_R", "output", N_WHEELSETS),
)
START = {"k_rail": 1.459e8, "c_rail": 1.459e5}  # N/m, N*s/m (1e7 lbf/ft, 1e4 lbf*s/ft)


class MinimalTrack(Fmi2Slave):
    author = "railcosim example"
    description = "Straight track (Track role of railcosim)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values = {}
        for name, causality, size in ROWS:
            self.values[name] = [START.get(name, 0.0)] * size
            for i in range(size):
                self.register_variable(Real(
                    f"{name}[{i + 1}]" if size > 1 else name,
                    causality=getattr(Fmi2Causality, causality),
                    variability=(Fmi2Variability.fixed if causality == "parameter"
                                 else Fmi2Variability.continuous),
                    start=self.values[name][i] if causality != "output" else None,
                    getter=lambda n=name, i=i: self.values[n][i],
                    setter=(None if causality == "output"
                            else lambda x, n=name, i=i: self.values[n].__setitem__(i, x))))

    def exit_initialization_mode(self):
        self._echo_rail()

    def _echo_rail(self):
        for side in "LR":  # a rigid rail: the parameters at every wheelset
            self.values[f"k_rail_{side}"][:] = [self.values["k_rail"][0]] * N_WHEELSETS
            self.values[f"c_rail_{side}"][:] = [self.values["c_rail"][0]] * N_WHEELSETS

    def do_step(self, current_time, step_size):
        self._echo_rail()  # the geometry is identically zero
        return True
