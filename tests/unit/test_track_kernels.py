"""The compiled Track kernel (fmus/track/kernels.py) against the numpy path (model.md §1.1).

Both run the one set of formulas (``geometry.faired_ramp``, ``layout_shape``,
``station_geometry``: arrays on the numpy path, scalars in the kernel); the kernel
must give the numpy path's values bit for bit, and the ramp its closed form (T-4)
with the branches of its definition. numba is a dependency: these tests do not skip.
"""

from __future__ import annotations

import numpy as np
import pytest

from railcosim.fmus.common import jit
from railcosim.fmus.track.geometry import (
    GEOMETRY_OUTPUTS,
    TrackLayout,
    faired_ramp,
    station_geometry,
)
from railcosim.fmus.track.kernels import track_outputs
from railcosim.fmus.track.slave import TrackSlave

FT = 0.3048


def test_numba_is_there():
    assert jit.AVAILABLE, "numba is a dependency of railcosim"


def test_the_ramp_is_its_two_parabolas():
    """(T-4) f = 2u² below 1/2, 1 - 2(1-u)² above, clipped: the definition's branches,
    bit for bit, at random points, the ends, the midpoint and outside [0, 1]."""
    u = np.concatenate((np.random.default_rng(0).uniform(-0.5, 1.5, 2000),
                        [0.0, 0.5, 1.0, -1e-300, 1.0 + 1e-16, np.nextafter(0.5, 1.0)]))
    c = np.clip(u, 0.0, 1.0)
    low = c <= 0.5
    f, fp = faired_ramp(u)
    np.testing.assert_array_equal(f, np.where(low, 2.0 * c**2, 1.0 - 2.0 * (1.0 - c) ** 2))
    np.testing.assert_array_equal(fp, np.where(low, 4.0 * c, 4.0 * (1.0 - c)))
    for k in range(0, u.size, 97):  # the same function on Python floats (the kernel's form)
        assert faired_ramp(float(u[k])) == (f[k], fp[k])


LAYOUTS = [TrackLayout(), TrackLayout(hand="right", tangent_length=20.0, spiral_length=45.72,
                                      curve_length=30.0, exit_spiral_length=60.0),
           TrackLayout(kind="tangent")]


@pytest.mark.parametrize("layout", LAYOUTS)
def test_kernel_equals_the_numpy_path(layout):
    """Every station of every segment (and beyond both ends): the kernel's outputs equal
    ``station_geometry`` on arrays, and the rails follow unchanged."""
    rng = np.random.default_rng(1)
    rails = rng.uniform(1e5, 2e8, 16)
    shape = layout.shape_parameters
    for _ in range(50):
        s = rng.uniform(-10.0, layout.exit_end + 10.0, 7)
        s[0] = rng.choice([layout.spiral_start, layout.curve_start, layout.curve_end,
                           layout.exit_end])
        out = np.empty(4 * 7 + 16)
        track_outputs(s, shape, rails, out)
        expected = np.concatenate((*station_geometry(s, *shape), rails))
        np.testing.assert_array_equal(out, expected)
        geo = layout.geometry(s)
        np.testing.assert_array_equal(out[:28], np.concatenate([geo[n] for n in
                                                                GEOMETRY_OUTPUTS]))


def _slave(monkeypatch, jit_env: str) -> TrackSlave:
    monkeypatch.setenv("RAILCOSIM_JIT", jit_env)
    s = TrackSlave(instance_name=f"track-jit{jit_env}")
    s.setup_experiment(0.0, None, None)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    return s


def test_the_slave_gives_the_same_outputs_both_ways(monkeypatch):
    """Track.fmu's slave with the kernel and on the numpy path (RAILCOSIM_JIT=0) over a
    run through the whole layout: every output equal."""
    slaves = [_slave(monkeypatch, "1"), _slave(monkeypatch, "0")]
    assert slaves[0]._compiled and not slaves[1]._compiled
    s_in = [vr for vr, var in slaves[0].vars.items() if var.name.startswith("s_station")]
    outs = [vr for vr, var in slaves[0].vars.items() if var.causality.name == "output"]
    offsets = np.array([0.0, -2.6, -15.8, -18.4, -1.3, -17.1, -9.2])
    end = slaves[0].layout.exit_end + 5.0
    for t in np.linspace(0.0, end / 13.0, 300):
        got = []
        for s in slaves:
            s.set_real(s_in, list(13.0 * t + offsets))
            got.append(s.get_real(outs))
            s.do_step(float(t), 1e-3)
        assert got[0] == got[1]


def _irregularities(tmp_path) -> dict:
    from railcosim.fmus.track.irregularity import (
        RunIn,
        csv_irregularity,
        psd_irregularity,
    )

    x = np.arange(0.0, 80.0, 0.25)
    rng = np.random.default_rng(3)
    path = tmp_path / "geometry.csv"
    rows = np.column_stack((x, 1e-3 * rng.normal(size=x.size),
                            1e-3 * rng.normal(size=x.size)))
    path.write_text("distance [m], alignment_left [m], alignment_right [m]\n"
                    + "\n".join(",".join(repr(float(v)) for v in r) for r in rows))
    return {"psd": psd_irregularity(4, 7, run_in=RunIn(5.0, 10.0), scale=1.3),
            "psd, alignment only": psd_irregularity(2, 1, gauge_scale=0.0,
                                                    run_in=RunIn(0.0, 0.0)),
            "csv": csv_irregularity(path, max_gap=0.3, run_in=RunIn(10.0, 5.0), scale=0.7)}


def test_irregularity_kernels_equal_the_numpy_path(tmp_path):
    """(T-11 ... T-15) The kernels of each source against ``Irregularity.__call__`` on
    arrays, before, across and after the run-in and beyond the measured data, to
    rounding: numpy's array loops round differently in the last bit (its complex
    products use fused multiply-adds where the CPU has them, its ``a**3`` is ``pow``;
    measured 4e-16 relative)."""
    from railcosim.fmus.track.kernels import irregularity_call

    rng = np.random.default_rng(4)
    for name, irr in _irregularities(tmp_path).items():
        kernel, args = irregularity_call(irr)
        for _ in range(40):
            s = np.concatenate((rng.uniform(-5.0, 95.0, 4), rng.uniform(0, 50, 3)))
            s_dot = rng.uniform(5.0, 15.0, 4)
            out = np.empty(16)
            kernel(s, s_dot, *args, out)
            y_l, y_r, d_l, d_r = irr(s[:4])
            expected = np.concatenate((y_l, y_r, d_l * s_dot, d_r * s_dot))
            np.testing.assert_allclose(out, expected, rtol=1e-13, atol=1e-18, err_msg=name)


def test_the_irregular_slave_gives_the_same_outputs_both_ways(monkeypatch):
    """TrackIrregular.fmu's slave (FRA class 4 PSD, its defaults) with the kernels and on
    the numpy path over 200 steps of a run: every output equal to rounding."""
    from railcosim.fmus.track.irregular_slave import TrackIrregularSlave

    slaves = []
    for env in "10":
        monkeypatch.setenv("RAILCOSIM_JIT", env)
        s = TrackIrregularSlave(instance_name=f"irregular-jit{env}")
        s.setup_experiment(0.0, None, None)
        s.enter_initialization_mode()
        s.exit_initialization_mode()
        slaves.append(s)
    assert slaves[0]._irr_call is not None and slaves[1]._irr_call is None
    s_in = [vr for vr, var in slaves[0].vars.items() if var.name.startswith("s_station")]
    outs = [vr for vr, var in slaves[0].vars.items() if var.causality.name == "output"]
    offsets = np.array([0.0, -2.6, -15.8, -18.4, -1.3, -17.1, -9.2])
    for k in range(200):
        t = 4.0 + k * 7.5e-4  # the leading wheelset 25 m past the run-in
        got = []
        for s in slaves:
            s.set_real(s_in, list(13.7 * t + 0.02 * np.sin(t) + offsets))
            got.append(np.array(s.get_real(outs)))
            s.do_step(t, 7.5e-4)
        np.testing.assert_allclose(got[0], got[1], rtol=1e-13, atol=1e-18)
    assert np.any(got[0][-16:] != 0.0)
