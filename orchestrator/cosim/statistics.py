"""Run statistics kept by the master: steps, rejections, mode changes, timing."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field


@dataclass(frozen=True)
class ModeChange:
    """Wheelset ``wheelset`` (1 = front) changed contact mode ``old -> new``.

    ``t_s`` is the accepted instant (the right end of the bracket); the switch
    lies in ``[t_left_s, t_s]``, whose width is below the locator's tolerance
    unless the step itself was smaller.
    """

    t_s: float
    t_left_s: float
    wheelset: int
    old: int
    new: int


@dataclass(frozen=True)
class Rejection:
    """A rejected step ``[t_s, t_s + h_s]``; reason ``"mode"`` or ``"error"``."""

    t_s: float
    h_s: float
    reason: str
    wheelsets: tuple[int, ...] = ()


@dataclass
class Statistics:
    """Everything the summary reports about the numerics of a run."""

    accepted: int = 0
    rejected: int = 0
    rejected_mode: int = 0
    rejected_error: int = 0
    min_step_s: float = float("inf")
    max_step_s: float = 0.0
    t_start_s: float = 0.0
    t_reached_s: float = 0.0
    wall_time_s: float = 0.0
    #: reference solver: Newton-secant corrections of the rail-velocity solves (T-17)
    loop_iterations: int = 0
    jacobian_updates: int = 0
    mode_changes: list[ModeChange] = field(default_factory=list)
    rejections: list[Rejection] = field(default_factory=list)

    @property
    def simulated_s(self) -> float:
        return self.t_reached_s - self.t_start_s

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time (> 1: faster than real time)."""
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0 else 0.0

    def note_step(self, h_s: float) -> None:
        self.accepted += 1
        if h_s < self.min_step_s:
            self.min_step_s = h_s
        if h_s > self.max_step_s:
            self.max_step_s = h_s

    def note_rejection(self, rejection: Rejection) -> None:
        self.rejected += 1
        if rejection.reason == "mode":
            self.rejected_mode += 1
        else:
            self.rejected_error += 1
        self.rejections.append(rejection)

    def as_dict(self) -> dict:
        """The ``steps`` block of summary.json."""
        return {
            "accepted": self.accepted,
            "rejected": self.rejected,
            "mode_changes": len(self.mode_changes),
            "min_step_s": self.min_step_s if self.accepted else None,
            "max_step_s": self.max_step_s if self.accepted else None,
        }

    def detail(self) -> dict:
        """Everything, for ``run_info`` in summary.json."""
        return {
            **self.as_dict(),
            "rejected_mode": self.rejected_mode,
            "rejected_error": self.rejected_error,
            "loop_iterations": self.loop_iterations,
            "jacobian_updates": self.jacobian_updates,
            "mode_change_list": [asdict(m) for m in self.mode_changes],
        }
