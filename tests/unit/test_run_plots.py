"""The run's PNGs carry the paper's units on a second axis (README "Results", report/plots.py):
lateral excursion in, angle of attack deg, force lb, work ft*lb/ft (issue 25 item 11:
aoa.png had none)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from railcosim.orchestrator.report import plots


def test_every_run_plot_has_the_papers_unit_on_a_second_axis(monkeypatch, tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    cols = {"t_s": t}
    for i in range(1, 5):
        cols[f"vehicle.y_ws[{i}]"] = 1e-3 * t
        cols[f"vehicle.psi_ws[{i}]"] = 2e-3 * t
    result = SimpleNamespace(columns=cols, stats=SimpleNamespace(mode_changes=[]),
                             scenario=SimpleNamespace(name="x", track=SimpleNamespace(
                                 hand="left")), complete=True)
    seen = {}

    def save(plt, fig, path):
        ax = fig.axes[0]
        sec = ax.child_axes[0] if ax.child_axes else None
        seen[path.name] = (ax.get_ylabel(), None if sec is None else sec.get_ylabel(), sec)
        plt.close(fig)
        return path

    monkeypatch.setattr(plots, "_save", save)
    plots.plot_all(result, tmp_path)
    assert {k: v[1] for k, v in seen.items()} == {
        "lateral.png": "y_ws [in]", "aoa.png": "psi_ws [deg]",
        "lateral_force.png": "lateral force [lb]", "work.png": "contact work [ft*lb/ft]"}
    # the deg axis reads the mrad axis: 10 mrad = 0.5730 deg
    sec = seen["aoa.png"][2]
    forward = sec._functions[0]
    assert forward(10.0) == pytest.approx(math.degrees(0.010), rel=1e-12)
