"""Run a piece of a test under a wall-clock alarm and measure the CPU time it took.

Hostile input used to hang `validate` for minutes; a test that feeds it must fail, not hang, on code without the
bounds. The alarm is generous (a busy shared machine stretches wall time); what a test asserts is the CPU time,
which other processes on the machine do not inflate.
"""

from __future__ import annotations

import contextlib
import signal
import time
from collections.abc import Iterator


class Took:
    cpu_s: float = 0.0


@contextlib.contextmanager
def within(wall_s: int = 30) -> Iterator[Took]:
    """Raise TimeoutError if the block runs past ``wall_s`` seconds; ``Took.cpu_s`` is its process CPU time."""

    def alarm(signum: int, frame: object) -> None:
        raise TimeoutError(f"still running after {wall_s} s: the input is not bounded")

    took = Took()
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(wall_s)
    start = time.process_time()
    try:
        yield took
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        took.cpu_s = time.process_time() - start
