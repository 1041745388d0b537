"""The compiled kernels of the Vehicle's step (kernels.py) against the numpy path.

The numpy implementation (eom, affine, integrator) is the
reference; the kernels implement the same equations and must equal it to rounding:
the affine form of a step (V-24) and its sub-step count (V-22), the sub-steps in all
nine damper-regime pairs and across the band edges (V-25, including a sub-step whose
RK4 stage leaves the regime while its end does not), the divergence flag (V-23), the
element-force outputs (V-5 ... V-12, V-20), and the slave driven both ways. numba is a
dependency: these tests do not skip.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_vehicle_affine import V, _clipped_rk4, _inputs, _state_in_regimes

from railcosim.analysis import vehicle_standalone as analysis
from railcosim.fmus.common import jit
from railcosim.fmus.common.slave_base import FmuInputError
from railcosim.fmus.vehicle import kernels as K
from railcosim.fmus.vehicle.affine import affine_step
from railcosim.fmus.vehicle.eom import (
    N_STATES,
    STATE_BOUNDS,
    STATE_NAMES,
    VehicleInputs,
    element_forces_prepared,
    frame_terms,
    initial_state,
    station_positions,
    track_frame_terms,
)
from railcosim.fmus.vehicle.integrator import (
    contact_step_limit,
    n_substeps,
    rk4_advance_prepared,
)
from railcosim.fmus.vehicle.parameter_set import TRUCK_DESIGNS, load_design
from railcosim.fmus.vehicle.slave import VehicleSlave

CASES = [(d, p) for d in TRUCK_DESIGNS for p in ("new_aar", "heumann")]
_KEYS = {"Fy_ws": "Fy", "Mz_ws": "Mz", "Tspin_ws": "Tspin", "dFy_dvy_ws": "dFy_dvy",
         "dMz_ddpsi_ws": "dMz_ddpsi", "dTspin_domega_ws": "dTspin_domega",
         "dFy_dy_ws": "dFy_dy"}


def test_numba_is_there():
    assert jit.AVAILABLE, "numba is a dependency of railcosim"


def _u(u: VehicleInputs) -> np.ndarray:
    """The kernels' input array (INPUT_ROWS) of ``u``."""
    return np.concatenate([getattr(u, _KEYS.get(name, name)) for name, _ in K.INPUT_ROWS])


def _at(u: VehicleInputs, x: np.ndarray) -> VehicleInputs:
    """``u`` with its reference states taken at ``x`` (as the slave holds them)."""
    u.vy_ref, u.dpsi_ref = x[15:19].copy(), x[19:23].copy()
    u.omega_ref, u.y_ref = x[30:34].copy(), x[0:4].copy()
    return u


def _close(got: np.ndarray, ref: np.ndarray, span: np.ndarray | None = None,
           rel: float = 1e-12) -> None:
    """Equal to rounding: rows of states (or outputs) within ``rel`` of each one's range
    ``span`` (default: over the rows of ``ref``), plus a few ulps of its magnitude (the
    spins carry V/r_o = 38.6 rad/s, their range is 1e-2 rad/s)."""
    span = np.ptp(ref, axis=0) if span is None else span
    tol = rel * span + 1e-14 * np.max(np.abs(ref), axis=0)
    bad = np.abs(got - ref) > tol
    assert not bad.any(), (np.argwhere(bad)[:5], np.max(np.abs(got - ref) / tol))


@pytest.mark.parametrize("design, profile", CASES)
@pytest.mark.parametrize("derivs", [False, True])
def test_affine_terms_equal_the_affine_step(design, profile, derivs):
    """(V-24, V-22) A, b, w0 and the sub-step limit from the raw inputs (the sub-step
    count from the limit is the one function ``terms.n_substeps``)."""
    p = load_design(design, profile)
    m = K.KernelModel.of(p).arrays()
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = initial_state(p, V) + rng.normal(0, 1e-3, N_STATES)
        u = _at(_inputs(rng, derivs), x)
        A_T, b, w0, lim = K.affine_terms(x, _u(u), V, u.T_drive, 0.0, m)
        fr = frame_terms(u, p)
        aff = affine_step(fr, p)
        assert np.max(np.abs(A_T.T - aff.A)) <= 1e-15 * np.max(np.abs(aff.A))
        assert np.max(np.abs(b - aff.b)) <= 1e-14 * np.max(np.abs(aff.b))
        np.testing.assert_array_equal(w0, aff.w0)
        assert lim == contact_step_limit(fr, p)


def test_an_unconnected_spin_derivative_is_the_estimate():
    """(V-19b) dTspin_domega all zero: the kernel uses the slave's estimate."""
    p = load_design("conventional", "new_aar")
    m = K.KernelModel.of(p).arrays()
    rng = np.random.default_rng(4)
    x = initial_state(p, V) + rng.normal(0, 1e-3, N_STATES)
    u = _at(_inputs(rng, True), x)
    u.dTspin_domega = np.zeros(4)
    A_T, b, _, lim = K.affine_terms(x, _u(u), V, u.T_drive, -3.0e4, m)
    u.dTspin_domega = np.full(4, -3.0e4)
    fr = frame_terms(u, p)
    aff = affine_step(fr, p)
    np.testing.assert_array_equal(A_T.T[30:34, 30:34], aff.A[30:34, 30:34])
    assert np.max(np.abs(b - aff.b)) <= 1e-14 * np.max(np.abs(aff.b))
    assert lim == contact_step_limit(fr, p)


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_every_regime_pair_equals_the_numpy_sub_steps(design):
    """(V-25) one communication step in each of the nine regime pairs (band, +T_o,
    -T_o per truck), with and without contact derivatives."""
    p = load_design(design, "new_aar")
    m = K.KernelModel.of(p).arrays()
    rng = np.random.default_rng(11)
    got, ref = [], []
    for r0 in (-1, 0, 1):
        for r1 in (-1, 0, 1):
            for derivs in (False, True):
                u = _inputs(rng, derivs)
                u.Fy, u.Mz = 1e-2 * u.Fy, 1e-2 * u.Mz
                fr = frame_terms(u, p)
                aff = affine_step(fr, p)
                x = _state_in_regimes(p, aff, rng, (r0, r1), inside=0.3)
                assert aff.regime(x) == (r0, r1)
                _at(u, x)
                y, n, k = K.step(x, x, 5e-4, 1e-4, _u(u), V, u.T_drive, 0.0, m)
                got.append(y)
                ref.append(rk4_advance_prepared(x, 0.0, 5e-4, 1e-4, frame_terms(u, p), p))
                assert k == -1
                assert n == n_substeps(5e-4, min(1e-4, contact_step_limit(fr, p)))
    _close(np.array(got), np.array(ref))


def _transient(p, x0, fr, n_steps, h=5e-4, n_sub=5):
    """States after each step: the numpy integrator, the kernel, clipped RK4."""
    aff = affine_step(fr, p)
    a, b, c = x0.copy(), x0.copy(), x0.copy()
    out = []
    for k in range(n_steps):
        a = rk4_advance_prepared(a, k * h, h, h / n_sub, fr, p)
        b, flag = K.advance(aff.A.T.copy(), aff.b, aff.W, aff.w0, aff.B, aff.c_o, aff.T_o,
                            b, h / n_sub, n_sub, STATE_BOUNDS)
        assert flag == -1
        for _ in range(n_sub):
            c = _clipped_rk4(aff, c, h / n_sub)
        out.append((a, b, c))
    return [np.array(t) for t in zip(*out, strict=True)], aff


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_sub_steps_across_the_band_edges_equal_the_numpy_path(design):
    """(V-25) a yaw transient crossing the band edges of both trucks many times, 400
    steps of 5 sub-steps: the kernel equals the numpy integrator to rounding."""
    p = load_design(design, "new_aar")
    rng = np.random.default_rng(5)
    fr = frame_terms(_inputs(rng, True), p)
    x0 = initial_state(p, V)
    x0[25:27] = [4.0 * p.T_o / p.c_o, -3.0 * p.T_o / p.c_o]  # both trucks saturated
    x0[10:12] = [2e-3, -1e-3]
    (A, B, C), aff = _transient(p, x0, fr, 400)
    regimes = [aff.regime(x) for x in A]
    assert sum(r != s for r, s in zip(regimes[:-1], regimes[1:], strict=True)) >= 2
    assert {r[0] for r in regimes} >= {0, 1} and {r[1] for r in regimes} >= {0, -1}
    _close(B, A)
    _close(B, C, rel=1e-9)  # and clipped RK4, as the numpy path (test_vehicle_affine)


def test_a_stage_leaving_the_regime_follows_the_numpy_rule():
    """(V-25) where an RK4 stage leaves the start regime and the sub-step's end does
    not, the numpy path keeps the frozen-regime map: so does the kernel (it is not
    clipped RK4 there)."""
    p = load_design("conventional", "new_aar")
    rng = np.random.default_rng(1)
    band = p.T_o / p.c_o
    h = 1e-4
    cases = 0
    got, ref_all = [], []
    for trial in range(600):
        u = _inputs(rng, trial % 2 == 0)
        fr = frame_terms(u, p)
        aff = affine_step(fr, p)
        x = initial_state(p, V) + rng.normal(0, 1e-4, N_STATES)
        target = np.array([band * rng.uniform(0.97, 1.03) * rng.choice([-1, 1]), 0.3 * band])
        x[25:27] += target - (aff.W @ x + aff.w0)
        x[10:12] += rng.normal(0, 1e-3, 2)
        ref = rk4_advance_prepared(x, 0.0, h, h, fr, p)
        y, flag = K.advance(aff.A.T.copy(), aff.b, aff.W, aff.w0, aff.B, aff.c_o, aff.T_o,
                            x, h, 1, STATE_BOUNDS)
        assert flag == -1
        got.append(y)
        ref_all.append(ref)
        k1 = aff.derivative(x)
        k2 = aff.derivative(x + 0.5 * h * k1)
        k3 = aff.derivative(x + 0.5 * h * k2)
        stages = [aff.regime(s) for s in (x + 0.5 * h * k1, x + 0.5 * h * k2, x + h * k3)]
        r = aff.regime(x)
        if aff.regime(ref) == r and any(s != r for s in stages):
            cases += 1
            # the rule matters here: clipped RK4 differs by far more than rounding
            assert np.max(np.abs(_clipped_rk4(aff, x, h) - ref) / np.abs(ref)) > 1e-9
    assert cases >= 1
    _close(np.array(got), np.array(ref_all))


def test_the_divergence_flag_names_the_first_sub_step_out_of_bounds():
    """(V-23) the kernel stops at the first sub-step out of bounds (or not finite)."""
    p = load_design("conventional", "new_aar")
    rng = np.random.default_rng(2)
    fr = frame_terms(_inputs(rng, False), p)
    aff = affine_step(fr, p)
    x = initial_state(p, V)
    A_T = aff.A.T.copy()
    bounds = STATE_BOUNDS.copy()
    y, flag = K.advance(A_T, aff.b, aff.W, aff.w0, aff.B, aff.c_o, aff.T_o, x, 1e-4, 5,
                        bounds)
    assert flag == -1
    # a bound the third sub-step crosses
    ys = [x]
    for _ in range(5):
        ys.append(rk4_advance_prepared(ys[-1], 0.0, 1e-4, 1e-4, fr, p, check=False))
    i = int(np.argmax(np.abs(ys[3] - ys[2])))
    bounds[i] = 0.5 * (abs(ys[2][i]) + abs(ys[3][i]))
    assert abs(ys[2][i]) < bounds[i] < abs(ys[3][i])
    y, flag = K.advance(A_T, aff.b, aff.W, aff.w0, aff.B, aff.c_o, aff.T_o, x, 1e-4, 5,
                        bounds)
    assert flag == 2
    _close(y[None], ys[3][None], np.ptp(np.array(ys), axis=0))
    b_nan = aff.b.copy()
    b_nan[0] = np.nan
    _, flag = K.advance(A_T, b_nan, aff.W, aff.w0, aff.B, aff.c_o, aff.T_o, x, 1e-4, 5,
                        STATE_BOUNDS)
    assert flag == 0


@pytest.mark.parametrize("design, profile", CASES)
def test_output_terms_equal_the_element_forces(design, profile):
    """(V-5 ... V-12, V-20) every output the kernel writes."""
    p = load_design(design, profile)
    m = K.KernelModel.of(p).arrays()
    rng = np.random.default_rng(8)
    band = p.T_o / p.c_o
    out = np.empty(K.N_OUTPUTS)
    key = {"gamma_b": "gamma", "w_rel_T": "w_rel"}
    for trial in range(10):
        u = _inputs(rng, True)
        x = initial_state(p, V) + rng.normal(0, 1e-3, N_STATES)
        x[25:27] += np.array([0.3, 4.0]) * band * (1 if trial % 2 else -1)
        K.output_terms(x, _u(u), V, m, out)
        ref = element_forces_prepared(x, track_frame_terms(u, p), p)
        pos = 0
        for name, size in K.OUTPUT_ROWS:
            r = ref[key.get(name, name)]
            scale = max(np.max(np.abs(r)), 1e-300)
            assert np.max(np.abs(out[pos:pos + size] - r)) <= 1e-13 * scale, name
            pos += size
        assert pos == K.N_OUTPUTS


def _slave(monkeypatch, jit_env, design="conventional", **params):
    monkeypatch.setenv("RAILCOSIM_JIT", jit_env)
    s = VehicleSlave(instance_name=f"vehicle-jit{jit_env}")
    s.v["truck_design"][...] = design
    s.v["speed"][...] = V
    for k, val in params.items():
        s.v[k][...] = val
    s.configure()
    return s


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
def test_the_slave_gives_the_same_run_both_ways(monkeypatch, design):
    """The slave with the kernels and with the numpy path (RAILCOSIM_JIT=0), driven by
    a spiral entry and the linear-creep stand-in from a yaw transient that crosses the
    band edges: states and every output equal to rounding over 300 steps."""
    p = load_design(design, "new_aar")
    slaves = [_slave(monkeypatch, "1", design), _slave(monkeypatch, "0", design)]
    assert slaves[0]._kernel is not None and slaves[1]._kernel is None
    track = analysis.RampSpiral(start=0.5, length=5.0, phi_c=analysis.balance_cant(V, 175.26))
    contact = analysis.LinearContact()
    band = p.T_o / p.c_o
    for s in slaves:
        s.x[25:27] = [4.0 * band, -3.0 * band]
        s.x[10:12] = [2e-3, -1e-3]
    h = 5e-4
    runs: list[list[np.ndarray]] = [[], []]
    states: list[list[np.ndarray]] = [[], []]
    for k in range(300):
        x = slaves[1].x  # the same inputs to both: those of the numpy run
        kap, dkap, ph, dph = track.at(station_positions(p, V * k * h))
        Fy, Mz, Ts, J = contact.forces(x, kap[0:4], p, V)
        for s, run, st in zip(slaves, runs, states, strict=True):
            for name, val in (("Fy_ws", Fy), ("Mz_ws", Mz), ("Tspin_ws", Ts),
                              ("dFy_dvy_ws", J[0]), ("dMz_ddpsi_ws", J[1]),
                              ("dTspin_domega_ws", J[2] if k % 2 else 0.0 * J[2]),
                              ("kappa", kap), ("dkappa_ds", dkap), ("phi_se", ph),
                              ("dphi_se_ds", dph)):
                s.v[name][...] = val
            s.step(k * h, h)
            s.update_outputs()
            st.append(s.x.copy())
            run.append(s._flat["Real"].copy())
    (got, ref), (sx, rx) = [np.array(r) for r in runs], [np.array(r) for r in states]
    w = ref[:, slaves[1]._flat_slice["w_rel_T"]]
    saturated = np.abs(p.c_o * w) > p.T_o
    assert (saturated[1:] != saturated[:-1]).sum() >= 2  # band edges crossed
    _close(sx, rx)
    _close(got, ref)


def test_divergence_gives_the_numpy_paths_error(monkeypatch):
    """(V-23) the same error, naming the same time and state, both ways."""
    messages = []
    for jit_env in ("1", "0"):
        s = _slave(monkeypatch, jit_env)
        s.v["Fy_ws"][...] = [5e7, 0.0, 0.0, 0.0]
        with pytest.raises(FmuInputError, match=r"diverged at t = 0\.\d+ s: v?y_ws\[1\]") as e:
            for n in range(200):
                s.step(n * 5e-4, 5e-4)
        messages.append(str(e.value))
    head = [m.split(" = ")[:2] for m in messages]  # time and state name; the value rounds
    assert head[0] == head[1]


def test_hardening_springs_use_the_numpy_path(monkeypatch):
    s = _slave(monkeypatch, "1", overrides="py_breakpoints = [0.5] in; "
               "py_slope_ratios = [3] -")
    assert s._kernel is None
    s.step(0.0, 5e-4)
    assert np.all(np.isfinite(s.x))
    with pytest.raises(ValueError, match="hardening"):
        K.KernelModel.of(s.params)


def test_the_linearisation_point_takes_the_evaluated_wheelsets_states(monkeypatch):
    """(V-19) The contact inputs are expanded about the states they were evaluated at:
    the *_eval inputs of each wheelset that gives them (omega_ws_eval > 0), the step's
    start state for the others and when none does."""
    s = _slave(monkeypatch, "1")
    rng = np.random.default_rng(9)
    s.x = s.x + rng.normal(0, 1e-3, N_STATES)
    assert s._linearisation_point() is s.x  # unconnected: omega_ws_eval = 0
    given = {"y_ws_eval": rng.normal(0, 1e-3, 4), "vy_ws_eval": rng.normal(0, 1e-2, 4),
             "dpsi_ws_eval": rng.normal(0, 1e-2, 4), "omega_ws_eval": np.full(4, 38.0)}
    states = {"y_ws_eval": "y_ws", "vy_ws_eval": "vy_ws", "dpsi_ws_eval": "dpsi_ws",
              "omega_ws_eval": "omega_ws"}
    for name, val in given.items():
        s.v[name][...] = val
    for connected in ([True] * 4, [False, True, False, True]):
        s.v["omega_ws_eval"][...] = np.where(connected, 38.0, 0.0)
        x_ref = s._linearisation_point()
        expected = s.x.copy()
        for name, state in states.items():
            idx = [STATE_NAMES.index(f"{state}[{i + 1}]") for i in range(4)]
            for i in range(4):
                if connected[i]:
                    expected[idx[i]] = s.v[name][i]
        np.testing.assert_array_equal(x_ref, expected)
