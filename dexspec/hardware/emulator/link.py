"""The emulator's two ends of a serial line: a pty served by a thread, and an in-process link.

`PtyLink` is a real device path (``/dev/pts/N``) that the driver opens like a USB2Dynamixel adapter; a thread reads
what the host writes and hands it to the emulator. `InProcessLink` answers every packet in the thread that writes it.

Why the second one: over a pty, a reply reaches the driver only once the emulator's thread has been scheduled, so on
a loaded host replies miss the driver's ~12 ms timeout, the bus "fails" and the watchdog stops a run in which nothing
was wrong. Over the in-process link the emulator handles a packet inside ``write`` and the reply is waiting by the
time the driver reads, whatever the host's load; only injected faults (lost, late, corrupt replies) make a
transaction fail. ``lockstep=1`` emulator URLs use it; the driver's port handler (`dexspec.hardware.driver.sdk`)
opens it when the port name starts with ``inproc://``, through the registry of `dexspec.hardware.ports`, so the
driver finds the link by name without importing the emulator.

The in-process link has just the pyserial surface the ROBOTIS SDK and `DynamixelBus.torque_off_all` use (write, read,
in_waiting, reset_input_buffer, close). On both links a late reply becomes readable ``late_s`` after it was sent
while other packets are answered meanwhile, as on a bus.
"""

from __future__ import annotations

import itertools
import os
import select
import sys
import threading
import time
import tty
from collections.abc import Callable

from dexspec.hardware.ports import register_link

_numbers = itertools.count(1)


class InProcessLink:
    """pyserial-like end of an emulated bus; ``handle(data)`` is the emulator's packet handler."""

    def __init__(self, handle: Callable[[bytes], None]):
        self._handle = handle
        self._rx = bytearray()
        self._pending: list[tuple[float, bytes]] = []  # late replies: (readable from time.monotonic(), bytes)
        self._lock = threading.Lock()
        self.is_open = True
        self.name = f"inproc://dxl-emulator-{next(_numbers)}"
        register_link(self.name, self)

    # what the emulator calls
    def deliver(self, data: bytes, delay_s: float = 0.0) -> None:
        with self._lock:
            if delay_s > 0:
                self._pending.append((time.monotonic() + delay_s, bytes(data)))
            else:
                self._rx += data

    # what the driver calls (pyserial's names)
    def write(self, data: bytes | list[int]) -> int:
        data = bytes(data)
        self._handle(data)
        return len(data)

    def _release(self) -> None:
        if self._pending:
            now = time.monotonic()
            due = [p for p in self._pending if p[0] <= now]
            self._pending = [p for p in self._pending if p[0] > now]
            for _, data in due:
                self._rx += data

    @property
    def in_waiting(self) -> int:
        with self._lock:
            self._release()
            return len(self._rx)

    def read(self, size: int = 1) -> bytes:
        with self._lock:
            self._release()
            out = bytes(self._rx[:size])
            del self._rx[:size]
            return out

    def reset_input_buffer(self) -> None:
        with self._lock:  # a reply still on its way (late) is not in the buffer yet, as on a real adapter
            self._release()
            self._rx.clear()

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self.is_open = False

    def shutdown(self) -> None:
        """The emulator's end: every packet was handled as it was written, so there is nothing left to drain."""
        register_link(self.name, None)


DRAIN_QUIET_S = 0.1  # PtyLink.shutdown: drained once the pty has been quiet this long (bytes reach the master late)


class PtyLink:
    """A pty pair and the thread that serves it; ``name`` is the slave's device path for the driver."""

    def __init__(self, handle: Callable[[bytes], None], idle: Callable[[], None] | None = None):
        self._handle = handle
        self._idle = idle  # called at least every 20 ms while the host sends nothing (timers of the servos)
        self._late: list[tuple[float, bytes]] = []  # late replies: (due time.monotonic(), bytes), soonest first
        self._late_lock = threading.Lock()
        self._stop = threading.Event()
        # The driver busy-polls the port while it waits for a reply; with the default 5 ms GIL switch interval the
        # serving thread (same process) would answer too late for the driver's timeout. Restored by shutdown().
        self._switch_interval = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch_interval, 1e-4))
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.name = os.ttyname(self._slave)
        self._thread = threading.Thread(target=self._serve, name="dxl-emulator", daemon=True)
        self._thread.start()

    def deliver(self, data: bytes, delay_s: float = 0.0) -> None:
        if delay_s > 0:  # on its way: written when due, and meanwhile other packets are answered
            with self._late_lock:
                self._late.append((time.monotonic() + delay_s, bytes(data)))
                self._late.sort(key=lambda item: item[0])
        else:
            self._write(data)

    def shutdown(self) -> None:
        """Handle every byte the host wrote (the thread drains the pty before it ends), then close the pty."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
        sys.setswitchinterval(self._switch_interval)

    def _serve(self) -> None:
        try:  # servos answer within microseconds whatever the host does: let this thread preempt busy processes
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), -10)
        except (OSError, AttributeError):
            pass  # not permitted (non-root): the emulator still works, with more reply jitter on a loaded host
        while True:
            stopping = self._stop.is_set()
            wait = DRAIN_QUIET_S if stopping else 0.02
            if self._late and not stopping:
                wait = min(wait, max(0.0, self._late[0][0] - time.monotonic()))
            try:  # once stopping, wait a little for bytes still in the pty's queue, then end
                ready, _, _ = select.select([self._master], [], [], wait)
            except (OSError, ValueError):
                return
            self._write_due()
            if not ready:
                if stopping:
                    return
                if self._idle is not None:
                    self._idle()
                continue
            try:
                data = os.read(self._master, 4096)
            except OSError:
                return
            self._handle(data)

    def _write_due(self) -> None:
        now = time.monotonic()
        with self._late_lock:
            due = [item for item in self._late if item[0] <= now]
            self._late = [item for item in self._late if item[0] > now]
        for _, data in due:
            self._write(data)

    def _write(self, data: bytes) -> None:
        try:
            os.write(self._master, data)
        except OSError:
            pass
