"""Compliance checks of a built FMU: fmpy's validator plus railcosim's promises.

Promises checked beyond ``fmpy.validation.validate_fmu`` (docs/architecture.md, "Promises"):
every Real variable carries a unit defined in ``UnitDefinitions``; the FMU can
get and set its state; ``ModelStructure`` lists ``InitialUnknowns`` when it has
outputs; every variable has a description.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Verdict:
    """Outcome of :func:`validate`: ``problems`` empty means compliant."""

    path: Path
    problems: list[str] = field(default_factory=list)
    n_variables: int = 0

    @property
    def compliant(self) -> bool:
        return not self.problems


def validate(path: Path) -> Verdict:
    """Validate one FMU file."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    verdict = Verdict(Path(path))
    if not Path(path).is_file():
        verdict.problems.append(f"{path}: no such file (run `railcosim build`)")
        return verdict
    try:
        verdict.problems.extend(f"fmpy: {p}" for p in validate_fmu(str(path)))
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises on unreadable archives or XML
        verdict.problems.append(f"{path}: cannot read: {exc}")
        return verdict
    verdict.n_variables = len(md.modelVariables)
    defined = {u.name for u in md.unitDefinitions}
    for var in md.modelVariables:
        if var.type == "Real":
            if not var.unit:
                verdict.problems.append(f"variable {var.name}: Real without a unit")
            elif var.unit not in defined:
                verdict.problems.append(
                    f"variable {var.name}: unit {var.unit!r} not in UnitDefinitions"
                )
        if not var.description:
            verdict.problems.append(f"variable {var.name}: no description")
    cs = md.coSimulation
    if cs is None:
        verdict.problems.append("no CoSimulation element")
    else:
        if not cs.canGetAndSetFMUstate:
            verdict.problems.append("canGetAndSetFMUstate is not true")
        if not cs.canSerializeFMUstate:
            verdict.problems.append("canSerializeFMUstate is not true")
    if md.outputs and not md.initialUnknowns:
        verdict.problems.append("ModelStructure has Outputs but no InitialUnknowns")
    return verdict
