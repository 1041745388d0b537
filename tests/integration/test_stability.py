"""Stability analysis of the full model (model.md §5): checks that can fail.

- Klingel's kinematic frequency of a free wheelset on the model's own contact (the
  table's rolling radius, arm and local conicity at the centre);
- the growth rate of a small hunting eigenvector integrated through the nonlinear
  reference model equals the eigenvalue's real part (saturated creep linearised at
  the centred state; and linear creep, where only the geometry is nonlinear);
- the eigenvalues do not depend on the perturbation size;
- the command's outputs and its refusals of bad input.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from railcosim.analysis.stability import LINEAR_MU, StabilityModel
from railcosim.analysis.stability_checks import (
    contact_centre,
    free_wheelset_model,
    growth_rate_check,
    klingel_frequency,
)
from railcosim.orchestrator.cli import app
from railcosim.orchestrator.engines.reference_system import model_inputs
from railcosim.orchestrator.study.runner import build_system
from railcosim.orchestrator.study.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "scenarios" / "paper"
DEMO = PAPER / "conventional_new_aar.toml"


def _system(fmu_dir, name="conventional_new_aar"):
    return model_inputs(build_system(load_scenario(PAPER / f"{name}.toml"), fmu_dir))


@pytest.mark.parametrize("name", ["conventional_new_aar", "conventional_heumann"])
def test_free_wheelset_on_the_model_contact_runs_at_klingel_frequency(fmu_dir, name):
    sm = StabilityModel(_system(fmu_dir, name))
    centre = contact_centre(sm)
    assert 0.04 < centre["conicity"] < 0.25  # new AAR 0.052, Heumann 0.200 (model.md §2.2)
    V = 2.0
    f = free_wheelset_model(sm, V).modes[0].frequency_Hz
    assert f == pytest.approx(klingel_frequency(V, centre["conicity"], centre["r0"],
                                                centre["a"]), rel=0.01)


@pytest.mark.parametrize("linear", [False, True])
def test_eigenvector_grows_through_the_nonlinear_model_at_the_eigenvalue_rate(fmu_dir, linear):
    sm = StabilityModel(_system(fmu_dir), "damper_removed", linear_creep=linear)
    if linear:
        sm.mu = LINEAR_MU  # integrate with the same creep law; the geometry stays nonlinear
    predicted, measured = growth_rate_check(sm, 50.0, amplitude=1.0e-5, t_end=0.2)
    assert predicted > 0.3  # hunting above the critical speed of this reading
    assert measured == pytest.approx(predicted, rel=0.01)


def test_eigenvalues_do_not_depend_on_the_perturbation_size(fmu_dir):
    system = _system(fmu_dir)
    lam = []
    for eps in (1e-5, 1e-7):
        modes = StabilityModel(system, "damper_removed", eps=eps).linearise(50.0).modes
        lam.append(np.array([m.eigenvalue for m in modes[:6]]))
    assert np.max(np.abs(lam[1] - lam[0])) < 1e-5 * np.max(np.abs(lam[0]))


def test_command_writes_both_readings(fmu_dir, tmp_path):
    out = tmp_path / "stab"
    res = CliRunner().invoke(app, ["stability", str(DEMO), "--speeds", "80..140 mph",
                                   "--n-speeds", "4", "--out", str(out), "--fmu-dir",
                                   str(fmu_dir)])
    assert res.exit_code == 0, res.output
    data = json.loads((out / "stability.json").read_text())
    for reading in ("damper_in_band", "damper_removed"):
        entry = data[reading]
        assert len(entry["speeds"]) == 4
        assert entry["speeds"][0]["eigenvalues"][0]["frequency_Hz"] >= 0.0
    # damper removed hunts inside the range, in band it does not (from 80 to 140 mph)
    vc = data["damper_removed"]["critical_speed_m_s"]
    assert 80 * 0.44704 < vc < 140 * 0.44704
    assert 0.5 < data["damper_removed"]["frequency_Hz"] < 10.0
    assert (out / "root_locus.png").is_file() and (out / "eigenvalues.csv").is_file()


def test_unstable_at_every_speed_is_stated(fmu_dir, tmp_path):
    res = CliRunner().invoke(app, ["stability", str(DEMO), "--speeds", "150..250 mph",
                                   "--n-speeds", "2", "--reading", "damper_removed",
                                   "--no-plots", "--out", str(tmp_path), "--fmu-dir",
                                   str(fmu_dir)])
    assert res.exit_code == 0, res.output
    assert "UNSTABLE at every speed" in res.output
    data = json.loads((tmp_path / "stability.json").read_text())
    assert data["damper_removed"]["critical_speed_m_s"] is None
    assert data["damper_removed"]["unstable_at_every_speed"] is True


@pytest.mark.parametrize("args,message", [
    (["--speeds", "250..20 mph"], "empty"),
    (["--speeds", "0..20 mph"], "> 0"),
    (["--speeds", "fast"], "LOW..HIGH"),
    (["--speeds", "20..30 parsecs"], "--speeds"),
    (["--on-scenario-track"], "tangent track"),
    (["--vehicle-param", "k_nope=1"], "not a vehicle parameter"),
    # the Vehicle FMU's own check of its overrides, as a run applies it
    (["--vehicle-param", "px_breakpoints=1"], "px_breakpoints.value = 1.0; allowed: a list"),
    (["--vehicle-param", "k_px=-1"], "k_px = -1.0 N/m; allowed: > 0.0"),
    (["--vehicle-param", "k_px=1e5 lbf"], "is a force; k_px needs a stiffness"),
    # names that are not Table 1 keys the model reads: where they are set instead
    (["--vehicle-param", "profile=5"], "set it with the scenario key contact.profile"),
    (["--vehicle-param", "truck_design=1"], "set it with the scenario key vehicle.truck"),
    (["--vehicle-param", "m_w=1000"], "override W_w in N"),
    (["--vehicle-param", "h_c=1"], "the model does not use it"),
])
def test_bad_input_exits_2_without_traceback(args, message, tmp_path):
    res = CliRunner().invoke(app, ["stability", str(DEMO), "--out", str(tmp_path), *args])
    assert res.exit_code == 2, res.output
    assert message in res.output
    assert "Traceback" not in res.output


@pytest.mark.slow
def test_large_disturbance_decays_below_and_grows_above_the_nonlinear_critical_speed(fmu_dir):
    """From 5 mm the demo vehicle settles at 50 m/s and hunts at 62.5 m/s (model.md §5.8);
    the linear in-band critical speed, 60.88 m/s, lies between."""
    from railcosim.analysis.stability_nonlinear import response

    system = _system(fmu_dir)
    low, high = response(system, 50.0, t_end=2.0), response(system, 62.5, t_end=2.0)
    assert not low.limit_cycle and low.window_peaks[-1] < 0.3 * low.window_peaks[0]
    assert high.limit_cycle and high.window_peaks[-1] > high.window_peaks[1]


def test_stability_figures_titles_apart_and_mph_beside_m_s(fmu_dir):
    """Issue 25 item 11: the root locus's figure title overlapped both (two-line) panel
    titles, and growth_rate.png had no paper-unit (mph) axis."""
    import matplotlib.pyplot as plt

    from railcosim.fmus.common.units import MPH
    from railcosim.orchestrator.study.stability_run import (
        growth_rate_figure,
        root_locus_figure,
        run_stability,
        speed_grid,
    )

    run = run_stability(load_scenario(DEMO), speed_grid(80 * MPH, 140 * MPH, 3),
                        fmu_dir=fmu_dir)
    fig = root_locus_figure(run)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    top = fig._suptitle.get_window_extent(renderer)
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert len(panels) == 2
    for ax in panels:
        assert not top.overlaps(ax.title.get_window_extent(renderer)), ax.get_title()
    (bar,) = [a for a in fig.axes if a.get_ylabel() == "speed [m/s]"]  # SI colour bar...
    assert [c.get_ylabel() for c in bar.child_axes] == ["speed [mph]"]  # ...and the paper's
    plt.close(fig)
    fig = growth_rate_figure(run)
    (ax,) = [a for a in fig.axes if a.get_xlabel() == "speed [m/s]"]
    (sec,) = ax.child_axes
    assert sec.get_xlabel() == "speed [mph]"
    assert sec._functions[0](44.704) == pytest.approx(100.0, rel=1e-12)  # 100 mph
    plt.close(fig)


def test_a_vehicle_param_reaches_the_model_in_si_or_in_its_unit(fmu_dir, tmp_path):
    """k_px in lbf/ft and the same value bare (SI) give the eigenvalues of the model with
    k_px set directly (not those of Table 1's k_px)."""
    from railcosim.fmus.common.units import FT, LBF

    k_px = 2.0e5  # lbf/ft (Table 1's conventional truck: 1.0e6 lb/ft)
    runs = {}
    for name, value in (("unit", f"{k_px:g}lbf/ft"), ("si", f"{k_px * LBF / FT!r}")):
        out = tmp_path / name
        res = CliRunner().invoke(app, ["stability", str(DEMO), "--speeds", "40..50 m/s",
                                       "--n-speeds", "2", "--reading", "damper_removed",
                                       "--no-plots", "--out", str(out), "--fmu-dir",
                                       str(fmu_dir), "--vehicle-param", f"k_px={value}"])
        assert res.exit_code == 0, res.output
        runs[name] = json.loads((out / "stability.json").read_text())
    assert runs["unit"]["vehicle_overrides"].endswith(f"k_px = {k_px:g} lbf/ft")
    assert runs["si"]["vehicle_overrides"].endswith(" N/m")
    direct = StabilityModel(_system(fmu_dir), "damper_removed",
                            {"k_px": k_px * LBF / FT}).linearise(40.0).least_damped
    table1 = StabilityModel(_system(fmu_dir), "damper_removed").linearise(40.0).least_damped
    for data in runs.values():
        first = data["damper_removed"]["speeds"][0]["eigenvalues"][0]
        assert complex(first["re"], first["im"]) == pytest.approx(direct.eigenvalue, rel=1e-9)
    assert abs(direct.eigenvalue - table1.eigenvalue) > 1e-3  # the parameter matters
