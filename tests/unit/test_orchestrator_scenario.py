"""Scenario files: units, validation messages, the paper's runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railcosim.orchestrator.errors import ScenarioError
from railcosim.orchestrator.study.scenario import (
    auto_end_time,
    load_scenario,
    scenario_from_dict,
)
from railcosim.orchestrator.study.scenario_values import parse_quantity

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper"
FT, LBF = 0.3048, 4.4482216152605

BASE = {
    "track": {"degrees": "10 deg", "spiral": "150 ft"},
    "vehicle": {"speed": "45 ft/s", "truck": "conventional"},
    "contact": {"profile": "new_aar"},
    "run": {"t_end": "6 s"},
}


def with_(**sections):
    data = {k: dict(v) for k, v in BASE.items()}
    for sec, kv in sections.items():
        data.setdefault(sec, {}).update(kv)
    return data


def problems(data) -> str:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data, Path("curve.toml"))
    return str(info.value)


def test_units_convert_to_si():
    sc = scenario_from_dict(with_(track={"rail_stiffness": "1.0e7 lbf/ft",
                                         "superelevation": "6 in"},
                                  vehicle={"axle_torque": "420 ft*lbf"}))
    assert sc.speed_m_s == pytest.approx(45 * FT)
    assert sc.track.spiral_length_m == pytest.approx(150 * FT)
    assert sc.track.rail_stiffness_N_per_m == pytest.approx(1e7 * LBF / FT)
    assert sc.track.superelevation_m == pytest.approx(0.1524)
    assert sc.axle_torque_Nm == pytest.approx(420 * FT * LBF)
    assert sc.track.radius_m == pytest.approx(573.686 * FT, rel=1e-4)  # 100 ft chord
    assert sc.policy == "paper" and sc.switch_tolerance_s == 1e-5


def test_balance_speed_of_the_10_deg_curve_is_45_ft_s():
    sc = scenario_from_dict(with_(vehicle={"speed": "balance"}))
    assert sc.speed_is_balance
    assert sc.speed_m_s / FT == pytest.approx(45.0, abs=0.5)


def test_unknown_key_suggests_the_nearest():
    msg = problems(with_(track={"spirl": "100 ft"}))
    assert "curve.toml: [track]: unknown key 'spirl'; did you mean 'spiral'?" in msg


def test_unknown_section_suggests_the_nearest():
    assert "unknown key 'vehicel'; did you mean 'vehicle'?" in problems(
        {**BASE, "vehicel": {}})


def test_missing_unit():
    msg = problems(with_(track={"spiral": 150}))
    assert "track.spiral = 150: missing unit" in msg


@pytest.mark.parametrize("key,text", [("spiral", "ft"), ("spiral", " ft"), ("tangent", "m"),
                                      ("rail_stiffness", "lbf/ft"), ("degrees", "deg")])
def test_a_unit_without_a_number_is_refused_like_a_number_without_a_unit(key, text):
    """pint alone reads "ft" as 1 ft, a value nobody wrote."""
    msg = problems(with_(track={key: text}))
    assert f'track.{key} = "{text}": missing number (a unit alone is not a value' in msg


@pytest.mark.parametrize("text,metres", [("25 ft", 25 * FT), ("+25ft", 25 * FT),
                                         (".5 m", 0.5), ("1e2 m", 100.0), (" 3 m", 3.0)])
def test_a_number_first_reads_with_or_without_a_space(text, metres):
    assert parse_quantity(text, "m") == (pytest.approx(metres), None)


def test_wrong_dimension_and_pound_mass_hint():
    msg = problems(with_(track={"rail_stiffness": "1.0e7 lb/ft", "spiral": "3 s"}))
    assert "use 'lbf' for pound force" in msg
    assert "track.spiral = \"3 s\": read as 3 second ('s'), which has dimension [time]" in msg


def test_out_of_range_names_value_and_allowed():
    msg = problems(with_(track={"spiral": "-3 m"}))
    assert 'track.spiral = "-3 m" (-3 m): out of range; allowed: > 0 and <= 2000 m' in msg


def test_bad_choice_lists_allowed():
    msg = problems(with_(vehicle={"truck": "radial"}))
    assert "allowed: conventional, self_steered, forced_steered" in msg


def test_every_problem_in_one_error():
    data = with_(track={"spirl": "1 ft", "radius": "575 ft"}, vehicle={"speed": 45},
                 contact={"friction": 3.0})
    del data["run"]
    msg = problems(data)
    assert msg.startswith("5 problem(s) in scenario curve.toml")
    for part in ("spirl", "exactly one of track.degrees", "vehicle.speed = 45: missing unit",
                 "contact.friction", "run.t_end is required"):
        assert part in msg


def test_step_keys_of_another_policy_are_reported():
    msg = problems(with_(step={"policy": "fixed", "tread_step": "1 ms"}))
    assert "step.tread_step is not used by policy 'fixed'" in msg


def test_coarse_tread_policy_takes_the_flange_step_only():
    from railcosim.orchestrator.cosim.step_policies import COARSE_TREAD_STEP_S, to_ns
    from railcosim.orchestrator.engines.cosim_engine import make_scenario_policy

    sc = scenario_from_dict(with_(step={"policy": "coarse_tread", "flange_step": "0.4 ms"}),
                            Path("curve.toml"))
    policy = make_scenario_policy(sc)
    assert policy.name == "coarse_tread" and policy.params.flange_step_s == pytest.approx(4e-4)
    assert policy.params.tread_step_s == COARSE_TREAD_STEP_S > 0.75e-3
    assert to_ns(policy.params.tread_step_s) == policy.propose(0, np.zeros(4))
    msg = problems(with_(step={"policy": "coarse_tread", "tread_step": "1 ms"}))
    assert "step.tread_step is not used by policy 'coarse_tread'" in msg


def test_fmu_overrides(tmp_path):
    data = with_()
    data["fmu"] = {"vehicle": {"path": "V.fmu", "parameters": {"k_px": "1.35e5 lbf/ft",
                                                                "label": "x", "n": 3}},
                   "wheelrial": {}}
    msg = problems(data)
    assert "unknown key 'wheelrial'; did you mean 'wheelrail'?" in msg
    del data["fmu"]["wheelrial"]
    sc = scenario_from_dict(data)
    assert sc.fmu_paths["vehicle"] == Path("V.fmu")
    p = sc.fmu_parameters["vehicle"]
    assert p["k_px"] == pytest.approx(1.35e5 * LBF / FT) and p["label"] == "x" and p["n"] == 3


@pytest.mark.parametrize("word", ["csv", "psd", "m", "s", "new_aar"])
def test_a_word_is_a_string_parameter_even_if_pint_knows_it(word):
    # 'csv' once became 10000.0 (pint reads it as centisievert-volt): only a string that
    # starts with a number is a quantity
    data = with_()
    data["fmu"] = {"track": {"path": "T.fmu", "parameters": {"irregularity_source": word,
                                                              "length": "5 m"}}}
    p = scenario_from_dict(data).fmu_parameters["track"]
    assert p["irregularity_source"] == word and p["length"] == pytest.approx(5.0)


def test_overrides_from_the_command_line(tmp_path):
    path = PAPER / "conventional_new_aar.toml"
    sc = load_scenario(path, {"vehicle.speed": '"40 ft/s"', "output.decimation": "5",
                              "track.hand": "right"})
    assert sc.speed_m_s == pytest.approx(40 * FT)
    assert sc.decimation == 5 and sc.track.hand == "right"
    with pytest.raises(ScenarioError, match="did you mean 'decimation'"):
        load_scenario(path, {"output.decimaton": "5"})


def test_auto_end_time():
    sc = scenario_from_dict(with_(run={"t_end": "auto"}))
    assert sc.t_end_s == pytest.approx((150 + 55) / 45 + 1.5, rel=1e-3)
    assert auto_end_time(sc.track, sc.speed_m_s, 0.0) < sc.t_end_s


def test_parse_quantity():
    assert parse_quantity("10 deg", "deg") == (10.0, None)
    v, err = parse_quantity("3 furlongs_per_fortnight", "m/s")
    assert v is None and "cannot parse" in err


def test_not_toml(tmp_path):
    f = tmp_path / "x.toml"
    f.write_text("[track\n")
    with pytest.raises(ScenarioError, match="x.toml: not valid TOML"):
        load_scenario(f)


PAPER_FILES = sorted(PAPER.glob("*.toml"))


def test_paper_scenarios_are_all_there():
    names = {p.stem for p in PAPER_FILES}
    mains = {f"{t}_{p}" for t in ("conventional", "self_steered", "forced_steered")
             for p in ("new_aar", "heumann")}
    assert mains <= names
    assert {"curvature_2p5deg", "curvature_5deg", "curvature_10deg"} <= names
    assert {f"spiral_{n}ft" for n in (25, 50, 100, 150, 200, 300)} <= names


@pytest.mark.parametrize("path", PAPER_FILES, ids=lambda p: p.stem)
def test_paper_scenario_is_valid_and_long_enough(path):
    sc = load_scenario(path)
    assert sc.name == path.stem
    assert sc.track.hand == "left"
    # every wheelset reaches the body of the curve and settles >= 1.5 s there
    assert sc.t_end_s >= auto_end_time(sc.track, sc.speed_m_s, 1.5) - 1e-9
    # the leading wheelset stays in the body of the curve until t_end
    assert sc.speed_m_s * sc.t_end_s < sc.track.spiral_length_m + sc.track.curve_length_m
    if path.stem.startswith("curvature"):
        assert sc.speed_is_balance
    else:
        assert sc.speed_m_s == pytest.approx(45 * FT)


def test_a_set_problem_names_the_override_and_what_was_parsed():
    path = PAPER / "conventional_new_aar.toml"
    with pytest.raises(ScenarioError) as err:
        load_scenario(path, {"vehicle.sped": "40ft/s", "vehicle.speed": "45 fts"})
    msg = str(err.value)
    assert msg.startswith(f"2 problem(s) in the --set override(s) of scenario {path}:")
    assert "--set vehicle.sped=40ft/s: [vehicle]: unknown key 'sped'; did you mean 'speed'?" in msg
    assert ("--set vehicle.speed = \"45 fts\": read as 45 foot ('ft'), which has dimension "
            "[length]; expected [length] / [time]") in msg


def test_wear_coefficient_set_default_name_and_file(tmp_path):
    assert scenario_from_dict(with_()).wear.name == "usfd_r8t"
    src = tmp_path / "curve.toml"
    (tmp_path / "mine.toml").write_text(
        'name = "mine"\n[wear]\nk_mild = 5.0\nmild_severe = 10.0\nsevere = 50.0\n'
        'severe_catastrophic = 80.0\nk_catastrophic = 60.0\nc_catastrophic = 4700.0\n'
        '[rcf]\nonset = 20.0\npeak_at = 60.0\nzero_at = 180.0\npeak = 1e-5\n')
    sc = scenario_from_dict(with_(wear={"coefficients": "mine.toml"}), src)
    assert sc.wear.name == "mine" and sc.wear.rcf.onset == 20.0


def test_bad_wear_coefficient_sets_name_scenario_file_and_key(tmp_path):
    text = problems(with_(wear={"coefficients": "usfd_r9t"}))
    assert 'curve.toml: wear.coefficients = "usfd_r9t": unknown coefficient set' in text
    assert "allowed: usfd_r8t" in text
    bad = tmp_path / "bad.toml"
    bad.write_text('[wear]\nk_mild = 5.3\nmild_severe = 80.0\nsevere = 55.0\n'
                   'severe_catastrophic = 77.2\nk_catastrophic = -61.9\nc_catastrophic = 0\n'
                   '[rcf]\nonset = 15.0\npeak_at = 65.0\nzero_at = 175.0\npeak = 5e-5\n')
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(with_(wear={"coefficients": str(bad)}), tmp_path / "curve.toml")
    text = str(info.value)
    assert f"{bad}: wear.severe_catastrophic = 77.2 must exceed wear.mild_severe = 80" in text
    assert f"{bad}: wear.k_catastrophic = -61.9: negative; allowed >= 0" in text
