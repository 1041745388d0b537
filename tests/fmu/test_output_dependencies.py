"""The modelDescription's output dependencies against the FMUs' actual behaviour.

The slaves recompute their outputs only when a declared dependency changes
(docs/interfaces.md, "When outputs are computed"), so a missing declaration would
silently give stale outputs. Independent check: for every input row, a fresh read
after perturbing it (from a restored snapshot, outputs not yet computed) is compared
with the unperturbed outputs; every output that changes must declare that input.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description

from railcosim.orchestrator.cosim.fmu_instance import FmuInstance

V, R0, Q, K, C = 13.716, 0.3556, 40e3, 1.46e8, 1.46e5

INPUTS = {
    "Track": {"s_station": np.array([80.0, 77.9, 67.0, 64.9, 79.0, 66.0, 72.5])},  # spiral
    "Vehicle": {"Fy_ws": np.array([2e3, -1e3, 5e2, 3e2]), "Mz_ws": np.full(4, 3e2),
                "Tspin_ws": np.full(4, -50.0), "kappa": np.full(7, 1 / 175.26),
                "dkappa_ds": np.full(7, 1e-4), "phi_se": np.full(7, 0.05),
                "dphi_se_ds": np.full(7, 1e-3), "dFy_dvy_ws": np.full(4, -1e5),
                "dMz_ddpsi_ws": np.full(4, -1e4), "dTspin_domega_ws": np.full(4, -1e3),
                "dFy_dy_ws": np.full(4, -1e6)},
    "WheelRail": dict(V=V, y_ws=np.array([0.001, 0.004, 0.006, 0.002]),
                      vy_ws=np.full(4, 5e-3), psi_ws=np.array([0.001, 0.002, 0.004, 0.006]),
                      dpsi_ws=np.full(4, 1e-3), omega_ws=np.full(4, V / R0),
                      Q_L=np.full(4, Q), Q_R=np.full(4, 1.1 * Q),
                      y_irr_L=np.full(4, 1e-4), v_irr_R=np.full(4, 1e-3),
                      k_rail_L=np.full(4, K),
                      k_rail_R=np.full(4, K), c_rail_L=np.full(4, C),
                      c_rail_R=np.full(4, C), kappa_ws=np.full(4, 1 / 175.26),
                      phi_se_ws=np.full(4, 0.1)),
}
PARAMS = {"Track": {}, "Vehicle": {"speed": V}, "WheelRail": {"profile_pair": "new_aar"}}


def _declared(fmu) -> dict[str, set[str]]:
    """Output row -> base names of the inputs its modelDescription Outputs entry lists."""
    deps: dict[str, set[str]] = {}
    for unknown in read_model_description(str(fmu)).outputs:
        row = unknown.variable.name.split("[")[0]
        deps.setdefault(row, set()).update(
            d.name.split("[")[0] for d in (unknown.dependencies or []))
    return deps


def _perturbed(value):
    v = np.atleast_1d(np.asarray(value, dtype=float))
    return v * 1.01 + 1e-4 * (1 + np.abs(v))


@pytest.mark.parametrize("identifier", ["Track", "Vehicle", "WheelRail"])
def test_every_output_that_moves_with_an_input_declares_it(fmu_path, identifier):
    declared = _declared(fmu_path(identifier))
    inst = FmuInstance(fmu_path(identifier), identifier.lower())
    try:
        inst.setup(PARAMS[identifier])
        for name, val in INPUTS[identifier].items():
            inst.set(name, val)
        inst.do_step(0.0, 5e-4)  # a generic state
        snap = inst.get_state()
        outputs = [r.name for r in inst.output_rows()]
        base = {o: np.atleast_1d(np.asarray(inst.get(o), dtype=float)) for o in outputs}
        checked = 0
        for name, val in INPUTS[identifier].items():
            inst.set_state(snap, 5e-4)  # outputs stale again: the next read computes them
            inst.set(name, _perturbed(val))
            moved = [o for o in outputs
                     if not np.allclose(np.atleast_1d(np.asarray(inst.get(o), dtype=float)),
                                        base[o], rtol=1e-13, atol=0.0)]
            undeclared = [o for o in moved if name not in declared[o]]
            assert not undeclared, f"{identifier}: {undeclared} move with {name}"
            checked += len(moved)
            inst.set(name, val)
        assert checked > 0  # the perturbations do reach the outputs
        inst.free_state(snap)
    finally:
        inst.close()


def test_the_check_finds_a_missing_declaration(fmu_path):
    """The Vehicle's wheel loads depend on the cant angle: dropping the declaration
    from the modelDescription would be caught (the check above is not vacuous)."""
    assert "phi_se" in _declared(fmu_path("Vehicle"))["Q_L"]
    inst = FmuInstance(fmu_path("Vehicle"), "vehicle")
    try:
        inst.setup(PARAMS["Vehicle"])
        for name, val in INPUTS["Vehicle"].items():
            inst.set(name, val)
        inst.do_step(0.0, 5e-4)
        snap = inst.get_state()
        q0 = np.asarray(inst.get("Q_L"))
        inst.set_state(snap, 5e-4)
        inst.set("phi_se", _perturbed(INPUTS["Vehicle"]["phi_se"]))
        assert not np.allclose(np.asarray(inst.get("Q_L")), q0, rtol=1e-13, atol=0.0)
        assert math.isfinite(float(np.sum(inst.get("Q_L"))))
        inst.free_state(snap)
    finally:
        inst.close()


def test_state_tier_read_first_does_not_leave_feedthrough_outputs_stale(fmu_path):
    """The master reads the Vehicle's stations and motions before the track geometry of
    the new instant is set, then the wheel loads: those must be the loads of the new
    geometry, exactly as an instance that got the geometry before any read."""
    u = INPUTS["Vehicle"]
    new_phi = _perturbed(u["phi_se"])
    a = FmuInstance(fmu_path("Vehicle"), "a")
    b = FmuInstance(fmu_path("Vehicle"), "b")
    try:
        for inst in (a, b):
            inst.setup(PARAMS["Vehicle"])
            for name, val in u.items():
                inst.set(name, val)
            inst.do_step(0.0, 5e-4)
        y_a = np.asarray(a.get("y_ws"))  # state tier only
        a.set("phi_se", new_phi)
        b.set("phi_se", new_phi)
        np.testing.assert_array_equal(np.asarray(b.get("y_ws")), y_a)
        for row in ("Q_L", "Q_R", "F_py", "M_sx"):
            np.testing.assert_array_equal(np.asarray(a.get(row)), np.asarray(b.get(row)))
        # and the state tier after a step is the new state, not the last read
        s_before = np.asarray(a.get("s_station"))
        for inst in (a, b):
            inst.do_step(5e-4, 5e-4)
        np.testing.assert_allclose(np.asarray(a.get("s_station")) - s_before, V * 5e-4,
                                   rtol=1e-9)
        np.testing.assert_array_equal(np.asarray(a.get("vy_ws")), np.asarray(b.get("vy_ws")))
    finally:
        a.close()
        b.close()
