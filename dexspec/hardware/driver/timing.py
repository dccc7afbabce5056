"""Fixed-rate scheduling of the control loop, and a record of how well it kept the rate.

Ticks are scheduled on an absolute grid (``t0 + k * period``), so a late tick does not delay the following ones;
a tick more than one period late re-anchors the grid (counted as an overrun) instead of bursting to catch up.
The sleep is coarse ``time.sleep`` until 1 ms before the deadline, then a short spin: OS sleeps overshoot by
0.1-1 ms, which at 40 Hz would already be a few per cent of the period.
"""

from __future__ import annotations

import time

import numpy as np


class LoopTimer:
    def __init__(self, period: float, spin_s: float = 1e-3):
        self.period = period
        self.spin_s = spin_s
        self.ticks: list[float] = []  # actual times of the ticks of the current segment
        self.intervals: list[float] = []  # all tick-to-tick intervals (across restarts)
        self.overruns = 0
        self._next: float | None = None

    def restart(self) -> None:
        """Start a new grid at the next call (after a reset, or a pause of the runtime between episodes)."""
        self._next = None
        self.ticks = []

    def wait(self) -> float:
        """Sleep until the next tick; returns the tick's actual time."""
        now = time.perf_counter()
        if self._next is None:
            self._next = now + self.period
        target = self._next
        if target - now > self.spin_s:
            time.sleep(target - now - self.spin_s)
        while time.perf_counter() < target:
            pass
        t = time.perf_counter()
        if self.ticks:
            self.intervals.append(t - self.ticks[-1])
        self.ticks.append(t)
        self._next = target + self.period
        if t - target > self.period:
            self.overruns += 1
            self._next = t + self.period
        return t

    def stats(self) -> dict[str, float]:
        """ticks, achieved_hz, jitter_p50_ms / jitter_p99_ms / jitter_max_ms (|interval - period|), overruns."""
        iv = np.asarray(self.intervals)
        if iv.size == 0:
            return {"ticks": 0.0}
        jitter = np.abs(iv - self.period) * 1e3
        return {
            "ticks": float(iv.size + 1),
            "achieved_hz": float(1.0 / iv.mean()),
            "jitter_p50_ms": float(np.percentile(jitter, 50)),
            "jitter_p99_ms": float(np.percentile(jitter, 99)),
            "jitter_max_ms": float(jitter.max()),
            "overruns": float(self.overruns),
        }
