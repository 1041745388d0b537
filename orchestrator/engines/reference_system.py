"""A system description run by the in-process reference solver (model.md §4.3).

The orchestrator's side of ``railcosim.analysis``: :func:`model_inputs` reads the
parameter values of the Track, Vehicle and WheelRail roles off a
:class:`~railcosim.orchestrator.cosim.system.SystemDescription` (the values the
co-simulation would set on the FMUs), and :func:`run_reference_system` runs the
reference solver on them with the orchestrator's Ctrl-C flag as its stop request,
raising the analysis's own input errors as :class:`CoSimulationError` with the same
message (what the reference solver raised before it left the orchestrator).
"""

from __future__ import annotations

from collections.abc import Callable

from railcosim.analysis.errors import ReferenceInputError
from railcosim.analysis.inputs import ModelInputs
from railcosim.analysis.reference_solver import ReferenceParams, ReferenceResult, run_reference

from .. import interrupt
from ..cosim.system import SystemDescription
from ..errors import CoSimulationError

#: the roles whose parameters the reference solver reads
ROLES = ("track", "vehicle", "wheelrail")


def model_inputs(system: SystemDescription) -> ModelInputs:
    """The analysis inputs of ``system``: the parameter values of each role (a copy)."""
    return ModelInputs(**{role: dict(system.components[role].parameters) for role in ROLES})


def run_reference_system(system: SystemDescription, t_end: float,
                         params: ReferenceParams | None = None,
                         progress: Callable[[float], None] | None = None) -> ReferenceResult:
    """:func:`~railcosim.analysis.reference_solver.run_reference` on ``system``'s
    parameters; a Ctrl-C (:mod:`..interrupt`) stops it after the current step."""
    try:
        return run_reference(model_inputs(system), t_end, params or ReferenceParams(), progress,
                             stop=interrupt.requested)
    except ReferenceInputError as exc:
        raise CoSimulationError(str(exc)) from exc
