"""The compiled contact evaluation (contact_kernels.py) equals the numpy one (contact_procedure).

Two implementations of the procedure of model.md §2.5 (broadcast arrays and masks
vs element loops and branches) around the same per-patch formulas (compiled in one,
interpreted on arrays in the other): every output of :class:`ContactResult` is
compared, over random kinematics that visit every branch of the consistency
procedure (C-33): single-point, two-point at either wheel, two-point rejected
towards the tread and towards the flange, hysteresis, out-of-range excursions and
flange climb.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from railcosim.fmus.common import jit
from railcosim.fmus.common.stations import N_WHEELSETS as N_WS
from railcosim.fmus.wheelrail.compiled_contact import CompiledContact, kinematics_array
from railcosim.fmus.wheelrail.contact_kernels import KIN_FIELDS
from railcosim.fmus.wheelrail.contact_procedure import (
    ContactInputError,
    Kinematics,
    evaluate_contact,
)
from railcosim.fmus.wheelrail.geometry_table import RuntimeTable
from railcosim.fmus.wheelrail.normal_problem import ContactParams
from railcosim.fmus.wheelrail.preprocessing.prebuild import builtin_table

V, R0, Q, K, C = 13.716, 0.3556, 40e3, 1.459e8, 1.459e5


@pytest.fixture(scope="module", params=["new_aar", "heumann"])
def table(request) -> RuntimeTable:
    return RuntimeTable.from_table(builtin_table(request.param))


def random_kinematics(rng: np.random.Generator, rt: RuntimeTable) -> Kinematics:
    """Excursions over the whole table (and a little past it), rates of curving size."""
    lo, hi = rt.y_range
    ons = [y for y in rt.onset_y.values() if y is not None]
    y = rng.uniform(1.05 * lo, 1.05 * hi, N_WS)
    if ons and rng.random() < 0.6:  # near a two-point onset, where the branches are
        y = rng.choice(ons, N_WS) + rng.normal(0.0, 3e-4, N_WS)
    return Kinematics(
        V=np.full(N_WS, rng.choice([0.0, 2.0, V])), y=y,
        vy=rng.normal(0.0, 0.05, N_WS), psi=rng.normal(0.0, 0.01, N_WS),
        dpsi=rng.normal(0.0, 0.05, N_WS), omega=np.full(N_WS, V / R0) * rng.uniform(0.99, 1.01),
        Q_L=rng.uniform(0.3, 1.5, N_WS) * Q, Q_R=rng.uniform(0.3, 1.5, N_WS) * Q,
        y_rail_L=rng.normal(0.0, 3e-4, N_WS), y_rail_R=rng.normal(0.0, 3e-4, N_WS),
        v_rail_L=rng.normal(0.0, 0.02, N_WS), v_rail_R=rng.normal(0.0, 0.02, N_WS),
        k_rail_L=np.full(N_WS, K), k_rail_R=np.full(N_WS, K), c_rail_L=np.full(N_WS, C),
        c_rail_R=np.full(N_WS, C), kappa=np.full(N_WS, rng.choice([0.0, 1 / 175.3, -1 / 300])),
        y_irr_L=rng.normal(0.0, 1e-4, N_WS), y_irr_R=rng.normal(0.0, 1e-4, N_WS),
        v_irr_L=rng.normal(0.0, 0.01, N_WS), v_irr_R=rng.normal(0.0, 0.01, N_WS))


def assert_same(a, b, where: str) -> None:
    """Every field equal to rounding: 1e-11 of the field's largest magnitude."""
    for name in a.__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, dict):
            for p in x:
                assert_close(x[p], y[p], f"{where}: {name}[{p}]")
        elif isinstance(x, np.ndarray):
            assert_close(x, y, f"{where}: {name}")
        else:
            assert x == y, f"{where}: {name}: {x!r} != {y!r}"


def assert_close(x, y, what: str) -> None:
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    assert x.shape == y.shape, what
    fin = np.isfinite(x)
    assert np.array_equal(fin, np.isfinite(y)) and np.array_equal(x[~fin], y[~fin]), what
    if fin.any():
        scale = max(float(np.max(np.abs(x[fin]))), 1e-12)
        err = float(np.max(np.abs(x[fin] - y[fin])))
        assert err <= 1e-11 * scale, (f"{what}: {x} vs {y} (after editing a module the "
                                      "kernel calls, delete its stale numba cache, "
                                      "fmus/wheelrail/__pycache__/contact_kernels*.nb*)")


@pytest.mark.parametrize("law, cases", [("kalker_cubic", 400), ("fastsim", 150)])
def test_compiled_equals_numpy_in_every_branch(table, law, cases):
    rng = np.random.default_rng(20261214)
    params = ContactParams(mu=0.3, creep_law=law)
    cc = CompiledContact(table, params, N_WS)
    seen = set()
    for case in range(cases):
        kin = random_kinematics(rng, table)
        prev = rng.integers(0, 3, N_WS)
        ref = evaluate_contact(table, params, kin, prev)
        got = cc.evaluate(kin, prev)
        assert_same(ref, got, f"case {case}")
        for k in range(N_WS):
            seen.add(("mode", int(ref.modes[k])))
            if ref.modes[k] == 0 and np.isfinite(ref.two_point_margin[k]):
                # two-point tried and rejected: back on the tread or on the flange alone
                steep = max(abs(ref.delta_L[k]), abs(ref.delta_R[k])) > 0.5
                seen.add(("rejected", "flange" if steep else "tread"))
            seen.add(("derail", int(ref.derail[k])))
            if prev[k] != 0 and ref.modes[k] == prev[k]:
                seen.add(("held", int(prev[k])))
    # the random cases visited the branches they are meant to (else the test proves little)
    need = {("mode", 0), ("derail", 0), ("derail", 2)}
    if table.onset_y["left"] is not None:
        need |= {("mode", 1), ("mode", 2), ("held", 1), ("held", 2), ("rejected", "tread"),
                 ("rejected", "flange"), ("derail", 1)}
    assert need <= seen, f"branches not visited: {need - seen}"


def test_kinematics_array_rows_follow_the_field_order():
    kin = Kinematics(**{f: np.full(2, float(k)) for k, f in enumerate(KIN_FIELDS)})
    arr = kinematics_array(kin, 2)
    assert arr[:, 0].tolist() == list(range(len(KIN_FIELDS)))


@pytest.mark.parametrize("field, value, match", [
    ("Q_R", 0.0, r"Q_R\[1\] = 0.0 N; allowed > 0"),
    ("y", math.inf, r"y\[1\] = inf; allowed: finite"),
    ("c_rail_L", -1.0, r"c_rail_L\[1\] = -1.0; allowed >= 0"),
])
def test_compiled_rejects_bad_inputs_as_the_numpy_path(table, field, value, match):
    base = random_kinematics(np.random.default_rng(1), table)
    arr = kinematics_array(base, N_WS)
    arr[KIN_FIELDS.index(field), 0] = value
    with pytest.raises(ContactInputError, match=match):
        CompiledContact(table, ContactParams(), N_WS).evaluate_array(arr, np.zeros(N_WS, int))


def test_compiled_evaluates_inputs_its_fast_test_rejects_but_the_full_check_allows(table):
    # finite values whose sum overflows fail the kernel's one-sum finiteness test; the
    # full check then allows them one by one, and the kernel evaluates after all
    arr = kinematics_array(random_kinematics(np.random.default_rng(2), table), N_WS)
    for name in ("k_rail_L", "k_rail_R"):
        arr[KIN_FIELDS.index(name)] = 1e308
    with np.errstate(over="ignore"):
        iterations = CompiledContact(table, ContactParams(), N_WS).evaluate_array(
            arr, np.zeros(N_WS, int))
    assert iterations >= 1


def test_switch_off_by_environment(monkeypatch):
    monkeypatch.setenv("RAILCOSIM_JIT", "0")
    assert not jit.enabled()
    monkeypatch.setenv("RAILCOSIM_JIT", "1")
    assert jit.enabled() == jit.AVAILABLE
