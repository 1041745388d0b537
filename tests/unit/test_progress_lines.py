"""ProgressLines: one line each time the run passes another tenth of its end time."""

from __future__ import annotations

import pytest

from railcosim.orchestrator.cosim.observers import ProgressLines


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


def test_a_batch_says_what_it_does_before_its_first_run_ends(tmp_path, capsys, monkeypatch):
    """``sweep`` and ``reproduce`` printed nothing until the first run finished (about
    two minutes for a paper run); ``execute`` now calls ``on_start`` once the cluster is
    up, before any run ends, and the CLI prints a line then."""
    from railcosim.orchestrator.cli.batch import start_line
    from railcosim.orchestrator.study import sweep

    class FakeClient:  # no cluster: the order of the calls is what is checked
        def submit(self, *args, **kwargs):
            raise RuntimeError("stop here")

        def close(self):
            pass

    calls = []
    task = sweep.RunTask(run_id="a", scenario_path="x.toml", out_dir=str(tmp_path / "a"),
                         inputs_digest="d")
    monkeypatch.setattr(sweep, "make_client", lambda *a: (FakeClient(), None))
    with pytest.raises(RuntimeError, match="stop here"):
        sweep.execute([task], tmp_path, on_start=calls.append)
    assert calls == [1]
    start_line(False)(2)
    assert capsys.readouterr().out == "2 run(s) started; a line as each one finishes\n"
    assert start_line(True) is None
