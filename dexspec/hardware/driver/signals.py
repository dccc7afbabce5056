"""Torque off when a hardware run is told to end: SIGTERM, SIGHUP and SIGQUIT run the latched safety stop, then exit.

Without a handler these signals end the process at once (a closed terminal, ``kill``, a job scheduler's stop), and
the fingers keep holding torque with nobody at the bus. While a `HardwareTask` is open its `SignalStop` is installed
(main thread only, where Python runs signal handlers): the handler broadcasts torque off first, straight to the
device, then latches the stop the watchdog would (`SafetyLayer.trip`: torque off on every servo, confirmed by a read)
and exits with ``128 + signum`` and one line on stderr. SIGINT keeps the trainer's own handler (finish the
iteration, then stop; see `dexspec.runtime.guards`), which also ends in torque off.

The signal may land in the middle of a bus transaction: Python runs the handler between two bytecodes of the main
thread, which can be inside the SDK, halfway through writing a packet or waiting for its reply. The broadcast goes
out regardless (our own encoder, no lock), the interrupted transaction is abandoned (it never resumes: the handler
exits), and the confirmation starts from a clean port; the servos' parser skips a half-written packet, and the
confirmation repeats the broadcast until every servo reads torque off. A second stop signal while the first is
handled broadcasts once more and exits at once (``os._exit``): a stop that hangs on a dead port cannot trap a person
who insists.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from types import FrameType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dexspec.hardware.driver.bus import DynamixelBus
    from dexspec.hardware.driver.safety import SafetyLayer

# SIGHUP and SIGQUIT are POSIX only (a pty, a Dynamixel adapter's tty: the hardware backend's platforms)
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP", "SIGQUIT") if hasattr(signal, name))


class SignalStop:
    """The handlers of `STOP_SIGNALS` for the duration of one hardware run (`install` ... `restore`)."""

    def __init__(self, safety: SafetyLayer, bus: DynamixelBus):
        self.safety = safety
        self.bus = bus
        self.received: int | None = None  # the first stop signal, once one has landed
        self._previous: dict[int, object] = {}

    def install(self) -> bool:
        """Take over the stop signals; False (nothing installed) outside the main thread, where Python cannot."""
        if threading.current_thread() is not threading.main_thread():
            return False
        for signum in STOP_SIGNALS:
            self._previous[signum] = signal.signal(signum, self._handle)
        return True

    def restore(self) -> None:
        """Give the signals back to whoever had them (the run is over: the robot is torque-off by then)."""
        for signum, previous in self._previous.items():
            try:
                signal.signal(signum, previous)  # type: ignore[arg-type]
            except (ValueError, TypeError):
                pass
        self._previous.clear()

    def stop(self, signum: int) -> bool:
        """Torque off on every servo (broadcast, latch, confirm); True once every servo has read back torque off."""
        name = signal.Signals(signum).name
        self.bus.torque_off_all()  # first of all, whatever the bus was doing
        self.bus.abandon_transaction()
        self.safety.trip(f"{name} received: the run was told to end; torque is off")
        flags = self.bus.torque_flags
        return len(flags) == len(self.bus.all_ids) and not any(flags.values())

    def _handle(self, signum: int, frame: FrameType | None) -> None:  # noqa: ARG002 (signal handler signature)
        if self.received is not None:  # a second signal while the first is handled: the stop is stuck, or a person
            self.bus.torque_off_all()  # insists; one more broadcast, and out at once
            os._exit(128 + signum)
        self.received = signum
        name = signal.Signals(signum).name
        try:
            confirmed = self.stop(signum)
        except Exception:  # noqa: BLE001 - whatever the bus did, the line and the exit code follow the broadcasts
            confirmed = False
        if confirmed:
            line = f"stopped: {name} received; torque is off on every servo (confirmed by a read)"
        else:
            line = (
                f"stopped: {name} received; torque off was broadcast, but not every servo confirmed it "
                "(check the robot)"
            )
        sys.stderr.write(line + "\n")
        sys.stderr.flush()
        raise SystemExit(128 + signum)
