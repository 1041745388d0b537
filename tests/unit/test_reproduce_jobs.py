"""What ``reproduce`` puts on its cluster (orchestrator/study/reproduce.py): the runs'
priorities and the side jobs with the runs each waits for."""

from __future__ import annotations

from pathlib import Path

from railcosim.orchestrator.study import reproduce as rp
from railcosim.orchestrator.study.locations import paper_dir
from railcosim.orchestrator.study.scenario import load_scenario


def test_longer_simulated_runs_come_first_and_every_run_before_the_stability(tmp_path):
    tasks = rp.tasks_for(rp.select(paper_dir()), tmp_path)
    t_end = {t.run_id: load_scenario(t.scenario_path).t_end_s for t in tasks}
    by_priority = sorted(tasks, key=lambda t: -t.priority)
    ends = [t_end[t.run_id] for t in by_priority]
    assert ends == sorted(ends, reverse=True)
    assert by_priority[0].run_id == max(t_end, key=t_end.get)
    assert min(t.priority for t in tasks) > rp.STABILITY_PRIORITY
    assert max(t.priority for t in tasks) < rp.FIGURE_PRIORITY


def test_side_jobs_wait_for_their_runs(tmp_path):
    tasks = rp.tasks_for(rp.select(paper_dir(), ["*_new_aar", "spiral_25ft"]), tmp_path)
    side = rp.side_jobs_for(tasks, tmp_path)
    jobs = {j.key: j for j in side.jobs}
    assert sorted(k for k in jobs if k.startswith("stability-")) == sorted(
        f"stability-{v}" for v in rp.STABILITY_VEHICLES)
    assert all(not jobs[f"stability-{v}"].needs for v in rp.STABILITY_VEHICLES)
    assert jobs["wear-conventional_new_aar"].needs == {"conventional_new_aar"}
    assert jobs["comparison-new_aar"].needs == {"conventional_new_aar", "self_steered_new_aar",
                                                "forced_steered_new_aar"}
    # no Heumann run in this batch: no Heumann figure job (the report says it is missing)
    assert not any("heumann" in k for k in jobs if not k.startswith("stability-"))
    assert jobs["comparison-new_aar"].args == (Path(tmp_path).resolve(), "new_aar")
    # fake runs (run_fn given): no stability, as before
    assert not any(j.key.startswith("stability-")
                   for j in rp.side_jobs_for(tasks, tmp_path, stability=False).jobs)


def test_write_stability_analyses_only_the_vehicles_not_done_on_the_cluster(tmp_path,
                                                                            monkeypatch):
    import json

    calls = []

    def entry(name, n_speeds=24, fmu_dir=None):
        calls.append(name)
        return {"error": "RuntimeError: here", "wall_time_s": 1.5}
    monkeypatch.setattr(rp, "stability_entry", entry)
    done = {v: {"critical_speed_m_s": 50.0, "frequency_Hz": 2.0, "mode": "m",
                "unstable_at_every_speed": False, "wall_time_s": 10.0}
            for v in rp.STABILITY_VEHICLES[1:]}
    data = json.loads(rp.write_stability(tmp_path, entries=done).read_text())
    assert calls == [rp.STABILITY_VEHICLES[0]]
    assert list(data["vehicles"]) == list(rp.STABILITY_VEHICLES)
    assert data["vehicles"][rp.STABILITY_VEHICLES[0]]["error"] == "RuntimeError: here"
    assert data["wall_time_s"] == 1.5 + 10.0 * (len(rp.STABILITY_VEHICLES) - 1)
