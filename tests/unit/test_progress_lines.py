"""ProgressLines: one line each time the run passes another tenth of its end time."""

from __future__ import annotations

from railcosim.orchestrator.engine.observers import ProgressLines


def test_one_line_per_tenth_whatever_the_step():
    lines: list[str] = []
    p = ProgressLines("demo", 2.0, lines.append)
    t = 0.0
    for h in [0.013] * 100 + [0.3] * 3 + [0.0001] * 10:  # small steps, then a few jumps
        t = min(t + h, 2.0)
        p.on_time(t)
    while t < 2.0:
        t = min(t + 0.05, 2.0)
        p.on_time(t)
    pct = [int(line.split("(")[1].split(" %")[0]) for line in lines]
    assert pct[0] == 10 and pct[-1] == 100
    assert all(b > a for a, b in zip(pct, pct[1:], strict=False))
    assert len(lines) <= 10
    assert lines[-1].startswith("demo: t = 2.000 of 2.000 s (100 %), wall ")


def test_a_batch_says_what_it_does_before_its_first_run_ends(capsys):
    """``sweep`` and ``reproduce`` printed nothing until the first run finished (about
    two minutes for a paper run); the display now starts with a line."""
    from railcosim.orchestrator.cli.batch import progress_display

    with progress_display(3, quiet=False) as on_record:
        first = capsys.readouterr().out
        assert first == "3 run(s): starting the cluster; a line as each run finishes\n"
        on_record({"run_id": "a", "status": "ok", "wall_time_s": 1.0}, 1, 3)
    assert capsys.readouterr().out == "[1/3] a: ok, 1.0 s\n"
    with progress_display(3, quiet=True) as on_record:
        assert on_record is None and capsys.readouterr().out == ""
