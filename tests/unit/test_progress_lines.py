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
