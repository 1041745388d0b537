"""The co-simulation algorithm: step, locate a contact-mode switch, step doubling.

One communication step from ``t`` to ``t + h`` (docs/model.md §4;
docs/orchestrator.md, "One communication step"), the FMUs at ``t`` after the
transfer:

1. snapshot every FMU's state and the transfer buffers (:meth:`Stepper.save`);
2. step every FMU over ``[t, t+h]`` and transfer at ``t + h`` (:meth:`Stepper.step`);
3. if any wheelset's contact mode differs from the mode at ``t``, reject:
   restore, bisect ``[t, t+h]`` (midpoints rounded to 1 ns) until the switch is
   bracketed within the locator's tolerance, accepting the sub-steps that keep
   the old modes as they come, then accept the step across the switch and go on
   with the new modes.

A policy with error control (:class:`~.step_policies.ErrorControlledPolicy`) has
each step taken once whole and once as two halves; the policy judges the
difference (Richardson). With the locator off (``locate=False``) every step is
accepted and a mode change is noted at the end of the step that crossed it.

The algorithm talks to the execution through :class:`Stepper` and reports what
it accepts, rejects, restores and switches through :class:`StepOutcome` (the
master keeps the time, the statistics and the observers). Time is integer
nanoseconds.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from ..errors import CoSimulationError
from .execution import Snapshot
from .statistics import ModeChange, Rejection
from .step_policies import ErrorControlledPolicy, StepPolicy, SwitchLocator, to_s


class Stepper(Protocol):
    """What the algorithm needs of the execution (:class:`~.execution.Execution`)."""

    @property
    def modes(self) -> np.ndarray: ...

    def step(self, t_ns: int, h_ns: int) -> np.ndarray: ...

    def save(self, slot: int, t_ns: int) -> Snapshot: ...

    def restore(self, snap: Snapshot) -> None: ...

    def free(self, snap: Snapshot) -> None: ...

    def error_values(self) -> np.ndarray: ...


class StepOutcome(Protocol):
    """What the algorithm reports, in the order it happens."""

    def accepted(self, t_ns: int, h_ns: int) -> None: ...

    def rejected(self, rejection: Rejection) -> None: ...

    def restored(self, t_ns: int) -> None: ...

    def switched(self, changes: list[ModeChange]) -> None: ...


class StepAlgorithm:
    """Steps an execution with a step policy and a switch locator.

    committed : the contact modes at the last accepted instant; the algorithm
        updates it in place when it accepts a step across a switch
    """

    def __init__(self, execution: Stepper, policy: StepPolicy, locator: SwitchLocator,
                 committed: np.ndarray, outcome: StepOutcome) -> None:
        self._error_policy: ErrorControlledPolicy | None = None
        if policy.error_control:
            if not isinstance(policy, ErrorControlledPolicy):
                raise TypeError(f"step policy {policy.name!r} has error_control but no "
                                "error_norm(y_whole, y_halves)")
            self._error_policy = policy
        self.execution = execution
        self.policy = policy
        self.locator = locator
        self.committed = committed
        self.outcome = outcome
        self._policy_at: dict[int, Any] = {}  # slot -> policy state at its snapshot
        self._compared: tuple[Any, memoryview, memoryview] | None = None  # _switched's

    def step(self, t: int, h: int) -> None:
        """Advance from ``t`` by at most ``h`` (less when a switch is located)."""
        if self.policy.error_control and h >= 2:
            self._double(t, h)
        elif not self.locator.params.locate:  # no rollback: accept, note any mode change
            self.execution.step(t, h)
            self.outcome.accepted(t, h)
            if self._switched():
                self._commit(t, t + h)
        else:
            snap = self._save(0, t)
            self.execution.step(t, h)
            if not self._switched():
                self.outcome.accepted(t, h)
                return
            self._reject(t, h, "mode")
            self._locate(snap, t, t + h)

    def _locate(self, snap: Snapshot, left: int, right: int, at_right: bool = True) -> None:
        """Bisect ``[left, right]`` whose right end has other modes; ``snap`` is at ``left``.

        ``at_right``: the FMUs are at ``right`` (the rejected attempt), else at ``left``.
        """
        tol = self.locator.tolerance_ns
        limit = self.locator.params.max_rejections
        rejections = 0
        while right - left > tol:
            mid = self.locator.midpoint(left, right)
            if at_right:
                self._restore(snap)
            self.execution.step(left, mid - left)
            if not self._switched():
                self.outcome.accepted(left, mid - left)
                left = mid
                if snap.slot != 0:
                    self.execution.free(snap)
                snap = self._save(0, left)
                at_right = False
            else:
                rejections += 1
                if rejections > limit:
                    raise CoSimulationError(
                        f"master: more than {limit} rejections locating a contact-mode "
                        f"switch near t = {to_s(mid):.9f} s (switch_locator.max_rejections)")
                self._reject(left, mid - left, "mode")
                right = mid
                at_right = True
        if not at_right:
            self.execution.step(left, right - left)
        self.execution.free(snap)
        self.outcome.accepted(left, right - left)
        self._commit(left, right)

    def _double(self, t: int, h: int) -> None:
        """Step doubling: ``[t, t+h]`` whole and as two halves; keep the halves or reject."""
        ex = self.execution
        snap0 = self._save(0, t)
        ex.step(t, h)
        if self._switched():
            self._reject(t, h, "mode")
            self._locate(snap0, t, t + h)
            return
        y_whole = ex.error_values()
        self._restore(snap0)
        half = h // 2
        ex.step(t, half)
        if self._switched():
            self._reject(t, half, "mode")
            self._locate(snap0, t, t + half)
            return
        snap1 = self._save(1, t + half)
        ex.step(t + half, h - half)
        if self._switched():  # accept the first half as it is, locate the switch in the second
            self._reject(t + half, h - half, "mode")
            ex.free(snap0)
            self._restore(snap1)
            self.outcome.accepted(t, half)
            self._locate(snap1, t + half, t + h, at_right=False)
            return
        policy = self._error_policy
        assert policy is not None  # step() doubles only with error control
        accept, _ = policy.judge(policy.error_norm(y_whole, ex.error_values()), h)
        if accept:
            ex.free(snap0)
            ex.free(snap1)
            self.outcome.accepted(t, h)
            return
        state = policy.get_state()  # keep the reduced step across the restore
        ex.free(snap1)
        self._restore(snap0)
        policy.set_state(state)
        ex.free(snap0)
        self._reject(t, h, "error")

    # ------------------------------------------------------------------ primitives
    def _switched(self) -> bool:
        """Any wheelset's mode after the last step differs from the committed one
        (compared through memoryviews of both, made once per modes buffer)."""
        modes = self.execution.modes
        cmp = self._compared
        if cmp is None or cmp[0] is not modes:
            if modes.shape != self.committed.shape or modes.dtype != self.committed.dtype:
                return not np.array_equal(modes, self.committed)
            cmp = self._compared = (modes, memoryview(modes), memoryview(self.committed))
        return cmp[1] != cmp[2]

    def _save(self, slot: int, t: int) -> Snapshot:
        snap = self.execution.save(slot, t)
        self._policy_at[slot] = self.policy.get_state()
        return snap

    def _restore(self, snap: Snapshot) -> None:
        self.execution.restore(snap)
        self.policy.set_state(self._policy_at[snap.slot])
        self.outcome.restored(snap.t_ns)

    def _reject(self, t: int, h: int, reason: str) -> None:
        """Report ``[t, t+h]`` rejected for ``reason`` (``"mode"``: the wheelsets whose
        mode changed, from the FMUs' current modes; ``"error"``)."""
        ws: tuple[int, ...] = ()
        if reason == "mode":
            ws = tuple(int(i) + 1
                       for i in np.flatnonzero(self.execution.modes != self.committed))
        self.outcome.rejected(Rejection(to_s(t), to_s(h), reason, ws))

    def _commit(self, t_left: int, t: int) -> None:
        """Take the FMUs' current modes as committed; report the changes in ``[t_left, t]``."""
        modes = self.execution.modes
        changes = [ModeChange(to_s(t), to_s(t_left), int(i) + 1, int(self.committed[i]),
                              int(modes[i])) for i in np.flatnonzero(modes != self.committed)]
        self.committed[...] = modes
        self.outcome.switched(changes)
