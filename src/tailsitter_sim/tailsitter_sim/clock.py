"""Sim time and steps: step k is at t_k = k / rate_hz (``Simulator.t``). What acts "at a sim
time" (a fault, a scheduled parameter change) acts from the first step boundary at or after it."""
from __future__ import annotations

import math


def step_at(t: float, rate_hz: float) -> int:
    """The first step k whose boundary k / rate_hz is at or after t (s)."""
    k = math.ceil(t * rate_hz)
    while k > 0 and (k - 1) / rate_hz >= t:
        k -= 1
    while k / rate_hz < t:
        k += 1
    return k


class StepSchedule:
    """Items due at sim times, handed out at step boundaries: each from the first step at or
    after its t (:func:`step_at`); in time order, items due at the same step in given order."""

    def __init__(self, timed, rate_hz: float) -> None:
        """``timed``: (t in s, item) pairs."""
        self.pending = [(k, item) for k, _, item in sorted(
            ((step_at(t, rate_hz), i, item) for i, (t, item) in enumerate(timed)), key=lambda d: d[:2])]
        """(step, item) not handed out yet, in the order :meth:`due` hands them out."""

    def due(self, k: int) -> list:
        """The items due at or before step k, not handed out before."""
        n = next((i for i, (step, _) in enumerate(self.pending) if step > k), len(self.pending))
        due, self.pending = [item for _, item in self.pending[:n]], self.pending[n:]
        return due
