"""TrackIrregular.fmu: a drop-in Track.fmu with irregular rails (model.md §1.3)."""

from __future__ import annotations

import math
import zipfile

import numpy as np
import pytest
from libcosim_host import LibcosimSystem  # tests/host (conftest.py puts it on sys.path)

from railcosim.fmus.buildtools.fmu_validate import validate
from railcosim.fmus.track.irregularity import RunIn, csv_irregularity, psd_irregularity
from railcosim.orchestrator.cosim.fmu_instance import FmuInstance, rows_of
from railcosim.orchestrator.cosim.interface_check import check_interface, role_interface
from railcosim.orchestrator.errors import CoSimulationError

K, C = 1.459e8, 1.459e5
PARAMS = {"spiral_length": 45.72, "curve_degrees": 10.0, "tangent_length": 20.0,
          "k_rail": K, "c_rail": C, "track_class": 3, "seed": 7,
          "run_in_origin": "track", "run_in_length": 5.0, "fade_length": 5.0}
STATIONS = np.array([40.0, 38.0, 25.0, 23.0, 39.0, 24.0, 31.5])
H = 5e-4
SPEED = 13.0


def schedule(k: int) -> tuple[float, np.ndarray]:
    t = k * H
    return t, STATIONS + SPEED * t


OUT = ("y_irr_L", "y_irr_R", "v_irr_L", "v_irr_R", "kappa")
GEOMETRY = ("kappa", "dkappa_ds", "phi_se", "dphi_se_ds", "k_rail_L", "c_rail_R")


def drive(inst: FmuInstance, k0: int, n: int, names: tuple[str, ...] = OUT) -> list[np.ndarray]:
    out = []
    for k in range(k0, k0 + n):
        t, s = schedule(k)
        inst.set("s_station", s)
        inst.do_step(t, H)
        out.append(np.concatenate([np.atleast_1d(inst.get(name)) for name in names]))
    return out


@pytest.fixture
def track(fmu_path):
    inst = FmuInstance(fmu_path("TrackIrregular"), "track")
    inst.setup(PARAMS)
    yield inst
    inst.close()


def test_fmpy_validate_is_clean(fmu_path):
    assert validate(fmu_path("TrackIrregular")).problems == []


def test_every_track_variable_is_provided_alike(fmu_path):
    from fmpy import read_model_description

    smooth = {v.name: v for v in read_model_description(str(fmu_path("Track"))).modelVariables}
    irregular = {v.name: v for v in
                 read_model_description(str(fmu_path("TrackIrregular"))).modelVariables}
    assert smooth, "Track.fmu has no variables"
    for name, var in smooth.items():
        other = irregular.get(name)
        assert other is not None, f"TrackIrregular.fmu lacks {name}"
        for attr in ("causality", "type", "unit", "variability", "valueReference"):
            assert getattr(other, attr) == getattr(var, attr), (name, attr)
    extra = sorted(set(irregular) - set(smooth))
    assert all(irregular[n].causality in ("parameter", "output") for n in extra)
    # and the orchestrator's role check accepts it as a track
    rows = rows_of(read_model_description(str(fmu_path("TrackIrregular"))))
    check_interface("track", str(fmu_path("TrackIrregular")), rows, role_interface("track"))


def test_outputs_equal_the_pure_model(track):
    irr = psd_irregularity(3, 7, run_in=RunIn(5.0, 5.0))
    s_prev = t_prev = None
    s_dot = np.zeros(4)
    for k in range(40):
        t, s = schedule(k)
        track.set("s_station", s)
        track.do_step(t, H)
        if s_prev is not None:
            s_dot = (s[:4] - s_prev) / (t - t_prev)
        s_prev, t_prev = s[:4], t
        y_l, y_r, d_l, d_r = irr(s[:4])
        # to rounding: the FMU's compiled kernel (fmus/track/kernels.py) rounds the
        # cosine sums' complex products in the last bit otherwise than numpy's array
        # loops (tests/unit/test_track_kernels.py); the numpy path is bit-identical
        for name, value in (("y_irr_L", y_l), ("y_irr_R", y_r), ("v_irr_L", d_l * s_dot),
                            ("v_irr_R", d_r * s_dot)):
            np.testing.assert_allclose(track.get(name), value, rtol=1e-13, atol=1e-18)
    # the irregularity is really there (class 3: about 12 mm RMS), the speed estimate right
    assert np.max(np.abs(track.get("y_irr_L"))) > 1e-4
    np.testing.assert_allclose(s_dot, SPEED, rtol=1e-9)


def test_scale_zero_is_the_smooth_track(fmu_path):
    smooth = FmuInstance(fmu_path("Track"), "smooth")
    flat = FmuInstance(fmu_path("TrackIrregular"), "flat")
    try:
        params = {k: v for k, v in PARAMS.items() if k in ("spiral_length", "curve_degrees",
                                                           "tangent_length", "k_rail", "c_rail")}
        smooth.setup(params)
        flat.setup(params | {"irregularity_scale": 0.0})
        a, b = drive(smooth, 0, 30, GEOMETRY), drive(flat, 0, 30, GEOMETRY)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
    finally:
        smooth.close()
        flat.close()


def test_state_round_trip_is_bit_identical(track):
    drive(track, 0, 20)
    state = track.get_state()
    first = drive(track, 20, 100)
    track.set_state(state, 20 * H)
    again = drive(track, 20, 100)
    for a, b in zip(first, again, strict=True):
        np.testing.assert_array_equal(a, b)
    blob = track.serialize_state(state)
    drive(track, 120, 10)
    track.set_state(track.deserialize_state(blob), 20 * H)
    again2 = drive(track, 20, 100)
    for a, b in zip(first, again2, strict=True):
        np.testing.assert_array_equal(a, b)
    track.free_state(state)


CSV = "# test geometry\ndistance [m],alignment_left [mm],alignment_right [mm]\n" + "\n".join(
    f"{0.5 * i},{3 * math.sin(0.05 * i)},{2 * math.cos(0.07 * i)}" for i in range(200))


def test_csv_source_absolute_and_relative_to_resources(fmu_path, tmp_path):
    path = tmp_path / "measured.csv"
    path.write_text(CSV)
    expected = csv_irregularity(path, run_in=RunIn(5.0, 5.0))(STATIONS[:4])
    params = PARAMS | {"irregularity_source": "csv", "csv_file": str(path)}
    with FmuInstance(fmu_path("TrackIrregular"), "csv_abs") as inst:
        inst.setup(params)
        inst.set("s_station", STATIONS)
        np.testing.assert_array_equal(inst.get("y_irr_L"), expected[0])
        np.testing.assert_array_equal(inst.get("y_irr_R"), expected[1])
    # a file shipped inside the FMU's resources folder, named relative to it
    unzip = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu_path("TrackIrregular")) as z:
        z.extractall(unzip)
    (unzip / "resources" / "geometry").mkdir()
    (unzip / "resources" / "geometry" / "m.csv").write_text(CSV)
    with FmuInstance(fmu_path("TrackIrregular"), "csv_rel", unzip_dir=unzip) as inst:
        inst.setup(params | {"csv_file": "geometry/m.csv"})
        inst.set("s_station", STATIONS)
        np.testing.assert_array_equal(inst.get("y_irr_L"), expected[0])


def test_run_in_measured_from_the_entry_spiral(fmu_path):
    # default origin: the entry spiral's start (tangent_length = 20 m here)
    params = PARAMS | {"run_in_origin": "spiral", "run_in_length": 3.0, "fade_length": 4.0}
    irr = psd_irregularity(3, 7, run_in=RunIn(23.0, 4.0))
    with FmuInstance(fmu_path("TrackIrregular"), "spiral") as inst:
        inst.setup(params)
        for wheelsets in ([10.0, 22.9, 23.0, 24.5], [27.0, 40.0, 60.0, 25.0]):
            inst.set("s_station", np.concatenate([wheelsets, [0.0, 0.0, 0.0]]))
            for side in (0, 1):  # to rounding (the compiled kernel, see above)
                np.testing.assert_allclose(inst.get(("y_irr_L", "y_irr_R")[side]),
                                           irr(np.array(wheelsets))[side], rtol=1e-13,
                                           atol=1e-18)
        assert np.all(irr(np.array([10.0, 22.9, 23.0]))[0] == 0.0)
        assert np.all(irr(np.array([24.5, 27.0, 40.0]))[0] != 0.0)


@pytest.mark.parametrize("params, match", [
    ({"track_class": 7}, r"track_class = 7; allowed: an integer 1..6"),
    ({"irregularity_source": "fourier"}, r"irregularity_source = 'fourier'; allowed: 'psd' "
     r"or 'csv'"),
    ({"irregularity_source": "csv", "csv_file": "/nonexistent/g.csv"},
     r"csv_file = '/nonexistent/g.csv': no such file"),
    ({"wavelength_min": 200.0}, r"wavelength_max = 100.0 m; allowed: finite and > "
     r"wavelength_min"),
    ({"run_in_origin": "station"}, r"run_in_origin = 'station'; allowed: 'spiral' or "
     r"'track'"),
    ({"run_in_length": -1.0}, r"run_in_length = -1.0 m; allowed: finite and >= 0"),
    ({"spiral_length": -3.0}, r"spiral_length = -3.0 m; allowed: > 0"),  # inherited checks
])
def test_bad_parameters_give_an_error_naming_them(fmu_path, params, match):
    inst = FmuInstance(fmu_path("TrackIrregular"), "bad")
    try:
        with pytest.raises(CoSimulationError, match=match):
            inst.setup(PARAMS | params)
    finally:
        inst.close()


def test_a_bad_csv_file_names_file_and_line(fmu_path, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("distance [m],alignment_left [m],alignment_right [m]\n0,0,0\n3,0,0\n")
    inst = FmuInstance(fmu_path("TrackIrregular"), "badcsv")
    try:
        with pytest.raises(CoSimulationError, match=r"bad.csv, line 3: distance = 3.0 m leaves "
                           r"a gap of 3 m"):
            inst.setup(PARAMS | {"irregularity_source": "csv", "csv_file": str(path)})
    finally:
        inst.close()


def test_libcosim_gives_the_same_outputs_as_fmpy(fmu_path):
    n = 25
    names = OUT + ("phi_se",)
    system = LibcosimSystem({"track": (fmu_path("TrackIrregular"), PARAMS)}, step=H)
    with FmuInstance(fmu_path("TrackIrregular"), "track_fmpy") as inst:
        inst.setup(PARAMS)
        for k in range(n):
            t, s = schedule(k)
            system.set("track", "s_station", s)
            inst.set("s_station", s)
            system.step(1)
            inst.do_step(t, H)
        for name in names:
            np.testing.assert_allclose(system.get("track", name), inst.get(name),
                                       rtol=1e-12, atol=0)
        assert np.any(inst.get("v_irr_L") != 0.0)


def test_loads_after_a_freed_track_fmu_in_the_same_process(fmu_path):
    # Both FMUs are built from fmus/track; each bundles it under its own package name
    # (identifier + source digest), so loading one after the other freed in the same
    # process runs each FMU's own code (a fresh interpreter, both orders).
    import subprocess
    import sys

    script = (
        "import sys\n"
        "from railcosim.orchestrator.cosim.fmu_instance import FmuInstance\n"
        "for path in sys.argv[1:]:\n"
        "    with FmuInstance(path, 'x') as inst:\n"
        "        inst.setup({})\n"
        "        inst.do_step(0.0, 1e-3)\n"
        "print('ok')\n"
    )
    smooth, irregular = str(fmu_path("Track")), str(fmu_path("TrackIrregular"))
    for order in ((smooth, irregular), (irregular, smooth)):
        proc = subprocess.run([sys.executable, "-c", script, *order], capture_output=True,
                              text=True, timeout=60)
        assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-2000:]
