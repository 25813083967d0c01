# Copyright 2026 The bladerotor_ros authors
# Licensed under the Apache License, Version 2.0 (see package.xml).
"""A detector's alarm over one scenario (:class:`DetectorTrace`), what scorecards are built from.

Its own module so that the detectors run on the workers (:mod:`.scorecard`,
:mod:`.btt_score`) and the scoring share it without importing each other.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

__all__ = ['DetectorTrace']


@dataclasses.dataclass(frozen=True)
class DetectorTrace:
    """A detector's alarm state changes over one scenario.

    A detector that names blades (blade tip timing) gives, per change, the blades its alarm
    names (``named``, parallel to ``changes``; None in an entry: this alarm names none; the
    whole field None: the detector names no blade); its
    alarm counts as a detection only while it names the cracked blades.
    ``revolution_times_s`` (the scenario's once-per-revolution times, s) give the latency in
    revolutions.
    """

    scenario_id: str
    duration_s: float
    changes: tuple[tuple[float, bool], ...]   # (time_s, alarm on?) in time order
    named: tuple[tuple[int, ...] | None, ...] | None = None   # None: names no blade
    revolution_times_s: tuple[float, ...] = ()

    def _states(self):
        for i, (t, on) in enumerate(self.changes):
            yield t, bool(on), (None if self.named is None else self.named[i])

    def first_detection(self, time_s: float, blades: Sequence[int] = ()
                        ) -> tuple[float, tuple[int, ...] | None] | None:
        """Return ``(time, named)`` of the first alarm at or after ``time_s`` naming ``blades``.

        An alarm that names no blade (``named`` None) counts; one naming blades counts only
        if they include every one of ``blades``.  None if there is no such alarm.
        """
        want = {int(b) for b in blades}

        def right(on: bool, named: tuple[int, ...] | None) -> bool:
            return on and (named is None or want <= set(named))

        on, named = False, None
        for t, on_t, named_t in self._states():
            if t > time_s and right(on, named):
                return time_s, named  # already on at time_s
            if t >= time_s and right(on_t, named_t):
                return t, named_t
            on, named = on_t, named_t
        return (time_s, named) if right(on, named) else None

    def wrong_blade_alarms(self, time_s: float, until_s: float, blades: Sequence[int]
                           ) -> list[tuple[int, ...]]:
        """Return the blade sets the alarm names in ``[time_s, until_s)`` without ``blades``.

        Each state of the alarm (from one change to the next) that overlaps the interval, is
        on and names blades that do not include every one of ``blades``, in time order.
        """
        want = {int(b) for b in blades}
        states = [(-math.inf, False, None), *self._states()]
        ends = [t for t, _, _ in states[1:]] + [math.inf]
        out: list[tuple[int, ...]] = []
        for (start, on, named), end in zip(states, ends):
            if start < until_s and end > time_s and on and named is not None \
                    and not want <= set(named):
                out.append(tuple(named))
        return out

    def revolutions_between(self, t0_s: float, t1_s: float) -> int | None:
        """Return the revolutions (OPR pulses) in ``(t0_s, t1_s]``, None without OPR times."""
        if not self.revolution_times_s:
            return None
        opr = np.asarray(self.revolution_times_s)
        return int(np.count_nonzero((opr > t0_s) & (opr <= t1_s)))

    def rising_edges(self) -> list[float]:
        """Return the times (s) at which the alarm went on."""
        state, out = False, []
        for t, on in self.changes:
            if on and not state:
                out.append(t)
            state = on
        return out

    def first_on_after(self, time_s: float) -> float | None:
        """Return the first time >= ``time_s`` at which the alarm is on, or None."""
        state = False
        for t, on in self.changes:
            if t > time_s and state:
                return time_s  # already on at time_s
            if t >= time_s and on:
                return t
            state = on
        return time_s if state else None
