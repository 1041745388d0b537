"""The reproduce report's stability section from OUT/stability_vehicles.json."""

from __future__ import annotations

import json

from railcosim.orchestrator.report.blocks import Document, Para, Table, render_markdown
from railcosim.orchestrator.report.document import write_report
from railcosim.orchestrator.report.stability_section import FILE, stability_blocks


def test_section_lists_each_vehicle_and_names_the_damper_reading(tmp_path):
    data = {"reading": "damper_removed", "speeds_m_s": [8.9408, 111.76], "n_speeds": 24,
            "wall_time_s": 35.0, "vehicles": {
                "conventional_new_aar": {"critical_speed_m_s": 41.78, "frequency_Hz": 2.80,
                                         "mode": "wheelset 2 15%"},
                "self_steered_heumann": {"critical_speed_m_s": None, "frequency_Hz": None,
                                         "unstable_at_every_speed": True},
                "forced_steered_heumann": {"error": "StabilityError: boom"}}}
    (tmp_path / FILE).write_text(json.dumps(data))
    doc = Document("t")
    doc.add(*stability_blocks(tmp_path))
    md = render_markdown(doc)
    assert "removed" in md and "41.78 m/s (93.5 mph)" in md
    assert "below 20 mph" in md and "failed: StabilityError: boom" in md
    table = next(b for b in doc.blocks if isinstance(b, Table))
    assert len(table.rows) == 3


def test_absent_file_is_said(tmp_path):
    blocks = stability_blocks(tmp_path)
    assert any(isinstance(b, Para) and "Not computed" in b.text for b in blocks)


def test_the_reproduce_report_carries_the_section(tmp_path):
    data = {"reading": "damper_removed", "speeds_m_s": [8.9408, 111.76], "n_speeds": 24,
            "wall_time_s": 35.0, "vehicles": {
                "conventional_heumann": {"critical_speed_m_s": 40.16, "frequency_Hz": 5.07,
                                         "mode": "truck 1 15%"}}}
    (tmp_path / FILE).write_text(json.dumps(data))
    md_path, html_path = write_report(tmp_path)
    md = md_path.read_text()
    section = md.split("## Linear stability on tangent track", 1)[1].split("\n## ", 1)[0]
    assert "yaw friction damper **removed**" in section
    assert "| conventional_heumann | 40.16 m/s (89.8 mph) | 5.07 | truck 1 15% |" in section
    assert "Linear stability on tangent track" in html_path.read_text()
