"""Vehicle parameter sets: Table 1 -> SI, and every kind of bad input (model.md §3.1)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from railcosim.fmus.vehicle.parameter_set import (
    PROFILES,
    TRUCK_DESIGNS,
    VehicleParameterError,
    builtin_params_path,
    load_design,
    load_params,
    parse_override,
)

TABLE = Path(__file__).resolve().parents[2].parent / "shared" / "spec" / "params_table1.csv"
# independent conversion factors (NIST): ft, lbf, slug, standard gravity
FT, LBF, SLUG, G0 = 0.3048, 4.4482216152605, 14.59390293720636, 9.80665


def _table(design: str, profile: str) -> dict[str, float]:
    if not TABLE.is_file():
        pytest.skip("../shared/spec/params_table1.csv not present")
    out = {}
    for r in csv.DictReader(TABLE.open()):
        a = r["applies_to"]
        if (a in ("all", design) or (a == "steered" and design != "conventional")) and \
                r["profile"] in ("all", profile):
            out[r["symbol"]] = float(r["value"])
    return out


@pytest.mark.parametrize("design", TRUCK_DESIGNS)
@pytest.mark.parametrize("profile", PROFILES)
def test_builtin_sets_equal_table_1_in_si(design, profile):
    p = load_design(design, profile)
    t = _table(design, profile)
    assert p.truck_design == design and p.profile == profile
    assert p.b == pytest.approx(t["b"] * FT, rel=1e-12)
    assert p.l_s == pytest.approx(t["l_s"] * FT, rel=1e-12)
    assert p.m_c == pytest.approx(t["W_c"] * LBF / G0, rel=1e-12)
    assert p.m_c == pytest.approx(t["W_c"] / (G0 / FT) * SLUG, rel=1e-9)  # lb/g in slug
    assert p.m_w == pytest.approx(t["W_w"] * LBF / G0, rel=1e-12)
    assert p.I_cz == pytest.approx(t["I_cz"] * SLUG * FT**2, rel=1e-12)
    assert p.k_px == pytest.approx(t["k_px"] * LBF / FT, rel=1e-12)
    assert p.c_o == pytest.approx(t["c_o"] * LBF * FT, rel=1e-12)
    assert p.T_o == pytest.approx(t["T_o"] * LBF * FT, rel=1e-12)
    # Table 1 prints 1.00e6 ft*lb/rad for the self-steered new AAR truck; the set reads it
    # as the self-steered Heumann entry, 1.00e3 (docs/calibration.md, linear stability)
    k_b2 = 1.0e3 if (design, profile) == ("self_steered", "new_aar") else t.get("k_b2", 0.0)
    assert p.k_b2 == pytest.approx(k_b2 * LBF * FT, rel=1e-12)
    assert p.k_s2 == pytest.approx(t.get("k_s2", 0.0) * LBF / FT, rel=1e-12)
    if design == "forced_steered":
        assert p.G == pytest.approx(p.b / p.l_s, rel=1e-12)
    else:
        assert p.G == 0.0


def _write(tmp_path, text: str, name="bad.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _base_text(design="forced_steered", profile="new_aar") -> str:
    return builtin_params_path(design, profile).read_text()


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace("[mass]", '[mass]\nW_x = { value = 1.0, unit = "lb", source = "x" }'),
     r"bad.toml: unknown key mass.W_x; allowed in \[mass\]"),
    (lambda s: "\n".join(ln for ln in s.splitlines() if not ln.startswith("k_py ")),
     r"bad.toml: missing key \[suspension\].k_py"),
    (lambda s: s.replace('k_py = { value = 750000.0, unit = "lb/ft"',
                         'k_py = { value = 750000.0, unit = "lb*s/ft"'),
     r"bad.toml: k_py.unit = 'lb\*s/ft' is a damping; k_py needs a stiffness"),
    (lambda s: s.replace('k_py = { value = 750000.0, unit = "lb/ft"',
                         'k_py = { value = 750000.0, unit = "furlong"'),
     r"bad.toml: k_py.unit = 'furlong' is not a known unit"),
    (lambda s: s.replace("W_c = { value = 70190.0", "W_c = { value = -70190.0"),
     r"bad.toml: W_c = -70190.0 lb; allowed: > 0.0 lb"),
    (lambda s: s.replace("k_sy = { value = 19500.0", "k_sy = { value = -1.0"),
     r"bad.toml: k_sy = -1.0 lb/ft; allowed: >= 0.0 lb/ft"),
    (lambda s: s.replace("G = { value = 0.15789473684210525", "G = { value = 0.3"),
     r"bad.toml: G = 0.3; allowed: within 1% of the kinematic gain b/l_s = 0.157895"),
    (lambda s: s.replace('truck_design = "forced_steered"', 'truck_design = "magnetic"'),
     r"bad.toml: meta.truck_design = 'magnetic'; allowed: conventional, self_steered, "
     r"forced_steered"),
    (lambda s: s.replace("[hardening]", "[hardening]\nfoo = 1"),
     r"unknown key hardening.foo"),
    (lambda s: s.replace("[steering]", "[steerage]"), r"unknown table \[steerage\]"),
    (lambda s: s.replace('px_breakpoints = { value = []', 'px_breakpoints = { value = [0.5]'),
     r"px_breakpoints has 1 values, px_slope_ratios 0"),
    (lambda s: s.replace('k_py = { value = 750000.0, unit = "lb/ft", source = "Table 1: primary '
                         'lateral stiffness" }', 'k_py = { value = 750000.0, unit = "lb/ft" }'),
     r"k_py has no source"),
])
def test_bad_files_give_an_error_naming_file_key_value_and_range(tmp_path, edit, match):
    path = _write(tmp_path, edit(_base_text()))
    with pytest.raises(VehicleParameterError, match=match):
        load_params(path)


def test_gain_override_is_accepted_only_when_explicit(tmp_path):
    path = _write(tmp_path, _base_text().replace("G = { value = 0.15789473684210525",
                                                  "G = { value = 0.12"))
    p = load_params(path, allow_gain_override=True)
    assert p.G == 0.12


def test_conventional_truck_must_have_no_interaxle_coupling(tmp_path):
    text = _base_text("conventional").replace('k_b2 = { value = 0.0', 'k_b2 = { value = 5.0')
    with pytest.raises(VehicleParameterError, match=r"k_b2 = 5.0 ft\*lb/rad for a conventional"):
        load_params(_write(tmp_path, text))


def test_unknown_design_and_missing_file():
    with pytest.raises(VehicleParameterError, match="truck_design = 'hover'; allowed: "
                       "conventional, self_steered, forced_steered"):
        load_design("hover", "new_aar")
    with pytest.raises(VehicleParameterError, match="parameter file not found"):
        load_params("/nonexistent/v.toml")


def test_overrides_convert_units_and_are_validated():
    ov = parse_override("k_px = 2.0e5 lb/ft; T_o = 0 ft*lb; py_breakpoints = [0.5, 1] in")
    assert ov["py_breakpoints"] == ([0.5, 1.0], "in")
    ov["py_slope_ratios"] = ([2.0, 4.0], "-")
    p = load_design("conventional", "new_aar", overrides=ov)
    assert p.k_px == pytest.approx(2.0e5 * LBF / FT)
    assert p.T_o == 0.0
    assert p.py_breakpoints == pytest.approx((0.0127, 0.0254))
    with pytest.raises(VehicleParameterError, match="override: unknown key 'k_pxx'"):
        load_design("conventional", "new_aar", overrides=parse_override("k_pxx = 1 lb/ft"))
    with pytest.raises(VehicleParameterError, match="override: k_px = -1.0 lb/ft"):
        load_design("conventional", "new_aar", overrides=parse_override("k_px = -1 lb/ft"))
    with pytest.raises(VehicleParameterError, match="not a number followed by a unit"):
        parse_override("k_px = soft lb/ft")
    assert math.isfinite(p.G)
