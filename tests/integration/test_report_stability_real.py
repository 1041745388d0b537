"""The reproduce report's stability section computed with the real model (one vehicle).

``study.reproduce.write_stability`` finds each paper vehicle's critical speed on a
coarse grid refined by Brent's method; checked here against the sign of the
least-damped real part computed directly on either side of it, and rendered into
the report.
"""

from __future__ import annotations

import json

import pytest

from railcosim.analysis.stability import StabilityModel
from railcosim.orchestrator.engines.reference_system import model_inputs
from railcosim.orchestrator.report.document import write_report
from railcosim.orchestrator.study import reproduce
from railcosim.orchestrator.study.locations import paper_dir
from railcosim.orchestrator.study.runner import build_system
from railcosim.orchestrator.study.scenario import load_scenario

MPH = 0.44704


def test_section_holds_a_critical_speed_where_the_real_part_changes_sign(
        fmu_dir, tmp_path, monkeypatch):
    name = "conventional_new_aar"
    monkeypatch.setattr(reproduce, "STABILITY_VEHICLES", (name,))
    path = reproduce.write_stability(tmp_path, n_speeds=3, fmu_dir=fmu_dir)
    data = json.loads(path.read_text())
    assert data["reading"] == "damper_removed" and data["n_speeds"] == 3
    entry = data["vehicles"][name]
    vc = entry["critical_speed_m_s"]
    assert vc is not None and 20 * MPH < vc < 250 * MPH
    system = model_inputs(build_system(load_scenario(paper_dir() / f"{name}.toml"), fmu_dir))
    below, above = (StabilityModel(system, "damper_removed").linearise(v).least_damped
                    for v in (vc - 0.05, vc + 0.05))
    assert below.eigenvalue.real < 0 < above.eigenvalue.real
    assert entry["frequency_Hz"] == pytest.approx(above.frequency_Hz, rel=0.01)
    md = write_report(tmp_path)[0].read_text()
    assert f"| {name} | {vc:.2f} m/s ({vc / MPH:.1f} mph) |" in md
