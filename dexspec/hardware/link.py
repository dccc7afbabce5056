"""An in-process serial link to the emulator: every packet is answered in the thread that writes it.

Why: with a pty, a reply reaches the driver only once the emulator's thread has been scheduled, so on a loaded host
replies miss the driver's ~12 ms timeout, the bus "fails" and the watchdog stops a run in which nothing was wrong.
Over this link the emulator handles a packet inside ``write`` and the reply is waiting by the time the driver reads,
whatever the host's load; only injected faults (lost, late, corrupt replies) make a transaction fail. ``lockstep=1``
emulator URLs use it; ``dexspec.hardware.bus`` opens it when the port name starts with ``inproc://``.

The object has just the pyserial surface the ROBOTIS SDK and `DynamixelBus.torque_off_all` use (write, read,
in_waiting, reset_input_buffer, close); late replies become readable ``late_s`` after they were sent, as on a bus.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable

_LINKS: dict[str, InProcessLink] = {}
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


def register(link: InProcessLink) -> str:
    _LINKS[link.name] = link
    return link.name


def unregister(name: str) -> None:
    _LINKS.pop(name, None)


def open_link(name: str) -> InProcessLink:
    """The link of a running in-process emulator; `OSError` (what pyserial raises) if none has that name."""
    link = _LINKS.get(name)
    if link is None:
        raise OSError(f"no in-process emulator is running at {name}")
    link.is_open = True
    return link
