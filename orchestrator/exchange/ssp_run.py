"""``railcosim run system.ssp``: a run (scenario and system) from an SSP package.

The system comes from the package's SSD and parameter sets
(:func:`~railcosim.orchestrator.exchange.ssp_load.load_ssp`), the run settings from the
scenario file embedded at export with the ``--set`` values stored beside it;
docs/interfaces.md (SSP export) and docs/orchestrator.md, "Engines".
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..study.scenario import load_scenario
from .ssp import SCENARIO_RESOURCE, SspError
from .ssp_load import load_ssp

#: Scenario sections whose values the SSP's parameter sets fix (``--set`` there is refused).
MODEL_SECTIONS = ("track", "vehicle", "contact", "fmu")


def load_ssp_run(path: Path, overrides: Mapping[str, Any], workdir: Path) -> tuple[Any, Any]:
    """(scenario, system) for ``railcosim run system.ssp``: the system from the SSD/SSVs,
    the run settings from the embedded scenario file with ``overrides`` ([run], [step],
    [output] only: the model values are the parameter sets')."""
    bad = [k for k in overrides if k.split(".", 1)[0] in MODEL_SECTIONS]
    if bad:
        raise SspError(f"{Path(path).name}: --set {', '.join(bad)}: the SSP's parameter sets "
                       "fix the model; allowed with an .ssp: run.*, step.*, output.*")
    system, text, stop, stored = load_ssp(path, workdir)
    if text is None:
        raise SspError(f"{Path(path).name}: no {SCENARIO_RESOURCE} (run settings) in the "
                       "package; export it with `railcosim export-ssp`")
    toml = Path(workdir) / f"{Path(path).stem}.toml"
    toml.write_bytes(text)
    sc = load_scenario(toml, {**stored, **overrides})
    if stop is not None and "run.t_end" not in overrides:
        sc = sc.with_updates(t_end_s=stop)
    return sc.with_updates(source=Path(path)), system
