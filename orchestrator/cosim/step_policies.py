"""Step-size policies and the switch locator.

Every policy is a small object built from a frozen params dataclass. Times are
integer nanoseconds. Call order, per communication step of the master:

1. ``h = policy.propose(t_ns, modes)`` : the step to try from ``t_ns`` given the
   contact modes at ``t_ns`` (the master clips it to the end time);
2. for policies with ``error_control = True`` (:class:`ErrorControlledPolicy`) the
   master takes the step once whole and once as two halves, asks
   ``policy.error_norm(y_whole, y_halves)`` for the scaled error norm and calls
   ``policy.judge(err, h)`` (accept when ``err <= 1``), which returns ``(accept, h_next)``;
3. ``policy.get_state()`` / ``policy.set_state(s)`` around every step, so a
   rejected step leaves the policy as it was.

:class:`SwitchLocator` holds the bisection tolerance used when a contact mode
changes inside a step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

NS = 1_000_000_000  #: nanoseconds per second


def to_ns(seconds: float) -> int:
    """Seconds to integer nanoseconds (rounded to nearest)."""
    return int(round(float(seconds) * NS))


def to_s(ns: int) -> float:
    return ns / NS


class StepPolicy(Protocol):
    """What the master needs from a step-size policy."""

    error_control: bool
    name: str

    def propose(self, t_ns: int, modes: np.ndarray) -> int: ...

    def judge(self, err: float, h_ns: int) -> tuple[bool, int]: ...

    def get_state(self) -> Any: ...

    def set_state(self, state: Any) -> None: ...


@runtime_checkable
class ErrorControlledPolicy(StepPolicy, Protocol):
    """A policy with ``error_control = True``: it also scales the step-doubling error."""

    def error_norm(self, y_whole: np.ndarray, y_halves: np.ndarray) -> float: ...


class _Stateless:
    error_control = False

    def judge(self, err: float, h_ns: int) -> tuple[bool, int]:  # pragma: no cover
        return True, h_ns

    def get_state(self) -> Any:
        return None

    def set_state(self, state: Any) -> None:
        pass


def _check_step(policy: str, key: str, value: float) -> None:
    """A communication step parameter must be finite and in (0, 1] s."""
    if not (math.isfinite(value) and 0.0 < value <= 1.0):
        raise ValueError(f"{policy} policy: {key} = {value!r} s; allowed: 0 < h <= 1 s")


#: the coarse_tread policy's tread step [s]: the demo within 0.5 % of the reference
#: solver on the leading outer wheel's figures (benchmarks/step_policy_study.py)
COARSE_TREAD_STEP_S = 3.0e-3


@dataclass(frozen=True)
class PaperPolicyParams:
    """The source study's steps (docs/orchestrator.md, step policies).

    tread_step_s : step while every wheelset is in single-point (tread) contact [s]
    flange_step_s : step while any wheelset is in two-point contact [s]
    """

    tread_step_s: float = 0.75e-3
    flange_step_s: float = 0.5e-3

    def __post_init__(self) -> None:
        for key in ("tread_step_s", "flange_step_s"):
            _check_step("paper", key, getattr(self, key))


class PaperPolicy(_Stateless):
    """0.75 ms with all wheelsets in tread contact, 0.5 ms with any in two-point contact."""

    name = "paper"

    def __init__(self, params: PaperPolicyParams | None = None) -> None:
        self.params = params or PaperPolicyParams()
        self._tread = to_ns(self.params.tread_step_s)
        self._flange = to_ns(self.params.flange_step_s)

    def propose(self, t_ns: int, modes: np.ndarray) -> int:
        return self._flange if modes.any() else self._tread


@dataclass(frozen=True)
class CoarseTreadParams(PaperPolicyParams):
    """The paper policy with a longer tread-contact step, measured on the demo
    (docs/orchestrator.md, "A longer step in tread contact").

    tread_step_s : step while every wheelset is in single-point (tread) contact [s]
    flange_step_s : step while any wheelset is in two-point contact [s]
    """

    tread_step_s: float = COARSE_TREAD_STEP_S
    flange_step_s: float = 0.5e-3


class CoarseTreadPolicy(PaperPolicy):
    """``COARSE_TREAD_STEP_S`` with all wheelsets in tread contact (the FMUs sub-step
    inside), 0.5 ms with any in two-point contact."""

    name = "coarse_tread"

    def __init__(self, params: CoarseTreadParams | None = None) -> None:
        super().__init__(params or CoarseTreadParams())


@dataclass(frozen=True)
class FixedPolicyParams:
    """step_s : the communication step [s]."""

    step_s: float = 0.5e-3

    def __post_init__(self) -> None:
        _check_step("fixed", "step_s", self.step_s)


class FixedPolicy(_Stateless):
    """The same step whatever the contact modes."""

    name = "fixed"

    def __init__(self, params: FixedPolicyParams | None = None) -> None:
        self.params = params or FixedPolicyParams()
        self._h = to_ns(self.params.step_s)

    def propose(self, t_ns: int, modes: np.ndarray) -> int:
        return self._h


@dataclass(frozen=True)
class StepDoublingParams:
    """Step doubling (Richardson) error control.

    initial_step_s, min_step_s, max_step_s : step bounds [s]
    rtol, atol : the error norm is ``max |y_h - y_h/2| / (atol + rtol |y_h/2|)`` over
        the error rows (default the Vehicle's wheelset kinematics; atol in their SI units)
    order : convergence order ``p`` of the co-simulation step (1 for zero-order hold
        coupling); the step scales by ``safety * err**(-1/(p+1))``
    safety, min_factor, max_factor : step-change limits
    """

    initial_step_s: float = 0.5e-3
    min_step_s: float = 1.0e-5
    max_step_s: float = 2.0e-3
    rtol: float = 1.0e-3
    atol: float = 1.0e-6
    order: int = 1
    safety: float = 0.9
    min_factor: float = 0.2
    max_factor: float = 2.0

    def __post_init__(self) -> None:
        problems = []
        if not 0.0 < self.min_step_s <= self.initial_step_s <= self.max_step_s <= 1.0:
            problems.append("need 0 < min_step_s <= initial_step_s <= max_step_s <= 1 s "
                            f"(got {self.min_step_s}, {self.initial_step_s}, {self.max_step_s})")
        if not (self.rtol >= 0 and self.atol > 0):
            problems.append(f"rtol = {self.rtol}, atol = {self.atol}; allowed rtol >= 0, atol > 0")
        if not (0 < self.min_factor < 1 < self.max_factor and 0 < self.safety <= 1):
            problems.append("need 0 < min_factor < 1 < max_factor and 0 < safety <= 1")
        if self.order < 1:
            problems.append(f"order = {self.order}; allowed >= 1")
        if problems:
            raise ValueError("step doubling policy: " + "; ".join(problems))


class StepDoublingPolicy:
    """Adaptive step from comparing one step of ``h`` with two of ``h/2``."""

    name = "step_doubling"
    error_control = True

    def __init__(self, params: StepDoublingParams | None = None) -> None:
        self.params = params or StepDoublingParams()
        self._h = to_ns(self.params.initial_step_s)
        self._hmin = to_ns(self.params.min_step_s)
        self._hmax = to_ns(self.params.max_step_s)

    def propose(self, t_ns: int, modes: np.ndarray) -> int:
        return self._h

    def error_norm(self, y_whole: np.ndarray, y_halves: np.ndarray) -> float:
        """``max |y_h - y_h/2| / (atol + rtol |y_h/2|)`` (0 for no error rows)."""
        p = self.params
        scale = p.atol + p.rtol * np.abs(y_halves)
        return float(np.max(np.abs(y_whole - y_halves) / scale)) if y_halves.size else 0.0

    def judge(self, err: float, h_ns: int) -> tuple[bool, int]:
        p = self.params
        if not math.isfinite(err):
            factor = p.min_factor
        elif err == 0.0:
            factor = p.max_factor
        else:
            factor = min(p.max_factor, max(p.min_factor, p.safety * err ** (-1.0 / (p.order + 1))))
        accept = err <= 1.0 or h_ns <= self._hmin
        h_next = int(min(self._hmax, max(self._hmin, round(h_ns * factor))))
        if accept:
            h_next = max(h_next, self._hmin)
        self._h = h_next
        return accept, h_next

    def get_state(self) -> Any:
        return self._h

    def set_state(self, state: Any) -> None:
        self._h = state


@dataclass(frozen=True)
class SwitchLocatorParams:
    """Bisection of a contact-mode switch.

    tolerance_s : the switching instant is bracketed within this width [s]
    max_rejections : rejections allowed while locating one switch (a guard)
    locate : ``False`` turns rollback off: no state is saved, every step is accepted
        and a mode change is recorded at the end of the step that crossed it (the
        plain fixed-step co-simulation that other masters run, benchmarks/bench_engines.py)
    """

    tolerance_s: float = 1.0e-5
    max_rejections: int = 64
    locate: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tolerance_s) and 1e-9 <= self.tolerance_s <= 1e-2):
            raise ValueError(f"switch locator: tolerance_s = {self.tolerance_s!r} s; "
                             "allowed: 1e-9 <= tol <= 1e-2")
        if self.max_rejections < 1:
            raise ValueError(f"switch locator: max_rejections = {self.max_rejections}; "
                             "allowed >= 1")


class SwitchLocator:
    """Holds the tolerance in ns; the bisection itself lives in the master."""

    def __init__(self, params: SwitchLocatorParams | None = None) -> None:
        self.params = params or SwitchLocatorParams()
        self.tolerance_ns = max(1, to_ns(self.params.tolerance_s))

    def midpoint(self, left_ns: int, right_ns: int) -> int:
        """Bisection midpoint rounded down to 1 ns."""
        return left_ns + (right_ns - left_ns) // 2


POLICIES = {"paper": (PaperPolicy, PaperPolicyParams),
            "coarse_tread": (CoarseTreadPolicy, CoarseTreadParams),
            "fixed": (FixedPolicy, FixedPolicyParams),
            "step_doubling": (StepDoublingPolicy, StepDoublingParams)}


def make_policy(name: str, params: dict[str, Any] | None = None) -> StepPolicy:
    """A policy by name with params (SI); ValueError naming the allowed ones."""
    try:
        cls, pcls = POLICIES[name]
    except KeyError:
        raise ValueError(f"step policy {name!r}; allowed: {', '.join(POLICIES)}") from None
    return cls(pcls(**(params or {})))
