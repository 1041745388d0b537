"""Compliance checks of a built FMU: fmpy's validator plus railcosim's promises.

First the archive itself (:func:`archive_problem`): every entry decompresses and
matches its CRC, as unpacking it for a run requires (fmpy's validator reads only
``modelDescription.xml``, so an FMU with a damaged binary or resource passed it).
Promises checked beyond ``fmpy.validation.validate_fmu`` (docs/architecture.md, "Promises"):
every Real variable carries a unit defined in ``UnitDefinitions``; the FMU can
get and set its state; ``ModelStructure`` lists ``InitialUnknowns`` when it has
outputs; every variable has a description.

A container FMU (``railcosim export-fmu``: fmpy's ``container_fmu`` with
``resources/container.json``, :func:`is_container`) gets every check but the two
of the state (``canGetAndSetFMUstate``, ``canSerializeFMUstate``): those promises
are the role FMUs' (a master rolls them back at a contact-mode switch), and fmpy's
container implements no ``fmi2GetFMUstate``; saying otherwise would be false. The
container is a whole system for a host's fixed-step run (docs/interfaces.md,
"Validation").
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class Verdict:
    """Outcome of :func:`validate`: ``problems`` empty means compliant."""

    path: Path
    problems: list[str] = field(default_factory=list)
    n_variables: int = 0
    #: a container FMU (:func:`is_container`): the state promises are not checked
    container: bool = False

    @property
    def compliant(self) -> bool:
        return not self.problems


def archive_problem(path: Path | str) -> str | None:
    """Why the file at ``path`` is not a readable FMU archive, or None: missing, not a
    zip file, no ``modelDescription.xml``, or an entry whose data does not decompress
    or fails its CRC (every entry is read, as unpacking does)."""
    path = Path(path)
    if not path.is_file():
        return f"{path}: no such file"
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        return f"{path}: not a readable FMU archive: {exc}"
    with zf:
        if "modelDescription.xml" not in zf.namelist():
            return f"{path}: not an FMU: the archive has no modelDescription.xml"
        for info in zf.infolist():
            try:
                with zf.open(info) as entry:
                    while entry.read(1 << 20):
                        pass
            except Exception as exc:  # BadZipFile (CRC), zlib.error, EOFError, OSError
                return f"{path}: damaged archive: entry {info.filename!r}: {exc}"
    return None


def is_container(path: Path | str, md: Any) -> bool:
    """Whether the FMU at ``path`` is an fmpy container (``railcosim export-fmu``)."""
    cs = md.coSimulation
    if cs is None or cs.modelIdentifier != "container_fmu":
        return False
    with zipfile.ZipFile(path) as zf:
        return "resources/container.json" in zf.namelist()


def validate(path: Path) -> Verdict:
    """Validate one FMU file."""
    # deferred: fmpy (cli/fmus.py imports this module: off every command's start-up,
    # railcosim --help)
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu  # deferred: fmpy, as above

    verdict = Verdict(Path(path))
    if not Path(path).is_file():
        verdict.problems.append(f"{path}: no such file (run `railcosim build`)")
        return verdict
    problem = archive_problem(path)
    if problem is not None:
        verdict.problems.append(problem)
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
    verdict.container = is_container(path, md)
    if cs is None:
        verdict.problems.append("no CoSimulation element")
    elif not verdict.container:
        if not cs.canGetAndSetFMUstate:
            verdict.problems.append("canGetAndSetFMUstate is not true")
        if not cs.canSerializeFMUstate:
            verdict.problems.append("canSerializeFMUstate is not true")
    if md.outputs and not md.initialUnknowns:
        verdict.problems.append("ModelStructure has Outputs but no InitialUnknowns")
    return verdict


def verdict_text(verdict: Verdict) -> str:
    """The verdict as ``railcosim validate`` and ``export-fmu`` print it."""
    name = verdict.path.name
    if not verdict.compliant:
        return (f"{name}: NOT compliant, {len(verdict.problems)} problem(s):\n"
                + "\n".join(f"  - {p}" for p in verdict.problems))
    kind = ("; a container: the state promises are the role FMUs'" if verdict.container
            else "")
    return (f"{name}: compliant ({verdict.n_variables} variables; fmpy validate: no "
            f"problems{kind})")
