"""The console script: Ctrl-C while the command line starts, or outside a command."""

from __future__ import annotations

import importlib.abc
import sys

import pytest

from railcosim.orchestrator import entry


class _InterruptingFinder(importlib.abc.MetaPathFinder):
    """Raises KeyboardInterrupt when the command line module is imported."""

    def find_spec(self, name, path=None, target=None):
        if name == "railcosim.orchestrator.cli":
            raise KeyboardInterrupt
        return None


def test_ctrl_c_while_starting_exits_130_with_one_line(monkeypatch, capsys):
    monkeypatch.delitem(sys.modules, "railcosim.orchestrator.cli", raising=False)
    monkeypatch.setattr(sys, "meta_path", [_InterruptingFinder(), *sys.meta_path])
    with pytest.raises(SystemExit) as info:
        entry.main()
    assert info.value.code == 130
    err = capsys.readouterr().err
    assert err == "railcosim: interrupted while starting; nothing was done\n"


def test_ctrl_c_outside_a_command_exits_130(monkeypatch, capsys):
    from railcosim.orchestrator import cli

    def interrupted() -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "app", interrupted)
    with pytest.raises(SystemExit) as info:
        entry.main()
    assert info.value.code == 130
    assert "Traceback" not in capsys.readouterr().err
