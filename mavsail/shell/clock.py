"""Clocks for the live loop: simulated seconds from the wall clock (with ``--speedup``), or in lockstep.

The loop asks a clock two things: what simulated time it is (``now_s``) and how many wall seconds to
wait until a simulated deadline (``wall_timeout_s``). Simulated time is computed from one fixed origin
(``sim_s = sim_origin_s + speedup * (wall_s - wall_origin_s)``), so deadlines are absolute and nothing
drifts over hours. When the machine cannot keep up, the loop calls :meth:`SpeedupClock.slip` to move the
origin forward instead of racing an ever-growing backlog; the clock counts what it slipped.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol


class Clock(Protocol):
    """What the live loop needs from a clock."""

    def now_s(self) -> float:
        """Simulated seconds now."""
        ...

    def wall_timeout_s(self, deadline_s: float) -> float:
        """Wall seconds to wait for simulated time ``deadline_s`` (0 if already reached)."""
        ...

    def slip(self, behind_s: float) -> None:
        """Give up ``behind_s`` simulated seconds the loop could not process in time."""
        ...


class SpeedupClock:
    """Simulated time that runs ``speedup`` times faster than a monotonic wall clock.

    Parameters
    ----------
    speedup
        Simulated seconds per wall second; 1 is real time.
    wall_s
        The monotonic wall clock (``time.monotonic`` by default), injectable for tests.
    start_s
        The simulated time at construction.
    """

    def __init__(self, speedup: float = 1.0, wall_s: Callable[[], float] = time.monotonic,
                 start_s: float = 0.0) -> None:
        if not speedup > 0 or speedup == float("inf"):
            raise ValueError(f"speedup must be a finite number > 0, got {speedup!r}")
        self.speedup = float(speedup)
        self._wall_s = wall_s
        self._wall_origin_s = wall_s()
        self._sim_origin_s = float(start_s)
        self.slipped_s = 0.0

    def now_s(self) -> float:
        """Simulated seconds now."""
        return self._sim_origin_s + (self._wall_s() - self._wall_origin_s) * self.speedup

    def restart(self, start_s: float) -> None:
        """Make simulated time ``start_s`` now: the loop calls this as it starts, at the boats' time.

        Wall time spent between building the clock and running the loop (building the boat, logging)
        would otherwise count as simulated time already due: at ``--speedup 1e9`` a millisecond of it
        is a million simulated seconds.
        """
        if not abs(start_s) < float("inf"):
            raise ValueError(f"start_s must be finite, got {start_s!r}")
        self._wall_origin_s = self._wall_s()
        self._sim_origin_s = float(start_s)

    def wall_timeout_s(self, deadline_s: float) -> float:
        """Wall seconds until simulated ``deadline_s``; 0 when it has passed."""
        return max(0.0, (deadline_s - self.now_s()) / self.speedup)

    def slip(self, behind_s: float) -> None:
        """Shift the origin so that simulated time is ``behind_s`` earlier than it would have been."""
        if behind_s > 0:
            self._sim_origin_s -= behind_s
            self.slipped_s += behind_s


class LockstepClock:
    """Simulated time that moves only when the caller says so (deterministic runs and tests).

    ``wall_timeout_s`` is always 0: a loop on this clock never sleeps, it processes what has arrived
    and whatever is due at the current simulated time.
    """

    def __init__(self, start_s: float = 0.0) -> None:
        self._now_s = float(start_s)
        self.speedup = float("inf")
        self.slipped_s = 0.0

    def now_s(self) -> float:
        """Simulated seconds now."""
        return self._now_s

    def advance(self, dt_s: float) -> float:
        """Move simulated time forward by ``dt_s`` (>= 0) and return the new time."""
        if not dt_s >= 0:
            raise ValueError(f"dt_s must be >= 0, got {dt_s!r}")
        self._now_s += dt_s
        return self._now_s

    def wall_timeout_s(self, deadline_s: float) -> float:
        """Always 0: lockstep time never waits for the wall clock."""
        return 0.0

    def slip(self, behind_s: float) -> None:
        """Nothing to slip: lockstep time is never behind."""
