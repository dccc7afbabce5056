"""How the emulated servos answer instruction packets: the X series' replies, writes and errors, and the faults
a real bus adds on the way (lost, corrupt and late packets, a dead return line, missing servos).

`ServoBus` is the half of `bus.Emulator` that serves packets; the other half (plant, clocks, servo state, the link)
is the emulator's own, and the attributes and methods this half uses of it are declared below. It is a separate
module so that each half can be read on its own: this one is the protocol as a servo sees it.
"""

from __future__ import annotations

import random
import threading
import time

from dexspec.hardware import protocol as P
from dexspec.hardware.calibration import Calibration
from dexspec.hardware.emulator.link import InProcessLink, PtyLink
from dexspec.hardware.emulator.servo import GoalRecord, Servo
from dexspec.hardware.ports import Faults

T = P.XTable
_GOALS = (T.GOAL_CURRENT, T.GOAL_VELOCITY, T.GOAL_POSITION)


class ServoBus:
    """The servos' side of Protocol 2.0: ping, read, write, reg-write/action, sync and bulk transfers, reboot."""

    # the emulator's state (set by `Emulator.__init__`)
    servos: dict[int, Servo]
    ids: list[int]
    calib: Calibration
    faults: Faults
    rng: random.Random
    lockstep_dt: float | None
    goal_log: list[GoalRecord]
    torque_log: list[tuple[float, int, bool]]
    packets_received: int
    _link: InProcessLink | PtyLink | None
    _lock: threading.RLock
    _reader: P.PacketReader
    _stop: threading.Event
    _t0: float
    _goals_received: dict[int, int]

    # what the emulator does between packets (`Emulator` implements them)
    def clock(self) -> float:
        raise NotImplementedError

    def _advance(self, dt: float) -> None:
        raise NotImplementedError

    def _tick_clock(self) -> None:
        raise NotImplementedError

    def _expire_bus_watchdogs(self) -> None:
        raise NotImplementedError

    def _reboot(self, s: Servo) -> None:
        raise NotImplementedError

    def _receive(self, data: bytes) -> None:
        """Handle the bytes the host wrote (the pty thread, or the writer's own thread over an in-process link)."""
        with self._lock:
            replies = []
            for packet, raw in self._reader.feed(data):
                self._tick_clock()
                self._expire_bus_watchdogs()  # a packet that comes too late finds the servo already halted
                replies.append(self._handle(packet, raw))
        for r in replies:  # outside the lock: tests read the servos meanwhile
            self._send(r)

    def _send(self, replies: list[bytes]) -> None:
        if not replies or self._stop.is_set():
            return  # nobody listens any more: a reply could only block on a full pty
        f = self.faults
        delay = f.late_s if f.late_rate and self.rng.random() < f.late_rate else 0.0
        out = bytearray()
        for r in replies:
            if f.crc_error_rate and self.rng.random() < f.crc_error_rate:
                r = r[:-1] + bytes([r[-1] ^ 0x5A])
            out += r
        link = self._link
        if link is not None:
            link.deliver(bytes(out), delay)

    def _present(self, sid: int) -> Servo | None:
        s = self.servos.get(sid)
        if s is None or sid in self.faults.missing_ids or time.monotonic() < s.silent_until:
            return None
        s.last_instruction = self.clock()  # an instruction packet reached it: its Bus Watchdog starts again
        return s

    def _status(self, s: Servo, error: int = 0, params: bytes = b"") -> bytes:
        if s.hw_error:
            error |= P.ERR_ALERT
        return P.encode_status(s.id, error, params)

    def _handle(self, pkt: P.Packet | None, raw: object) -> list[bytes]:
        self.packets_received += 1
        f = self.faults
        if pkt is None:
            return []  # a servo ignores a corrupt packet (the driver times out)
        if f.drop_rate and self.rng.random() < f.drop_rate:
            return []  # lost on the way to the servos
        replies = self._dispatch(pkt)
        return [] if f.dead else replies

    def _dispatch(self, pkt: P.Packet) -> list[bytes]:
        inst, prm = pkt.instruction, pkt.params
        if inst == P.SYNC_WRITE:
            self._sync_write(prm)
            return []
        if inst == P.SYNC_READ:
            addr, size = P.from_bytes(prm[0:2]), P.from_bytes(prm[2:4])
            if self.lockstep_dt is not None and addr <= T.PRESENT_POSITION.address < addr + size:
                self._advance(self.lockstep_dt)  # one control tick per state read, whatever the wall clock did
            return [self._read_reply(s, addr, size) for sid in prm[4:] if (s := self._present(sid))]
        if inst == P.BULK_READ:
            out = []
            for k in range(0, len(prm) - 4, 5):
                sid, addr, size = prm[k], P.from_bytes(prm[k + 1 : k + 3]), P.from_bytes(prm[k + 3 : k + 5])
                if s := self._present(sid):
                    out.append(self._read_reply(s, addr, size))
            return out
        if pkt.id == P.BROADCAST_ID:
            targets = [s for sid in sorted(self.servos) if (s := self._present(sid))]
            replies = [self._single(s, inst, prm) for s in targets]
            return [r for r in replies if r] if inst == P.PING else []
        s = self._present(pkt.id)
        if s is None:
            return []
        reply = self._single(s, inst, prm)
        return [reply] if reply else []

    def _read_reply(self, s: Servo, addr: int, size: int) -> bytes:
        if addr + size > T.SIZE:
            return self._status(s, P.ERR_DATA_LENGTH)
        return self._status(s, 0, bytes(s.table[addr : addr + size]))

    def _single(self, s: Servo, inst: int, prm: bytes) -> bytes | None:
        if inst == P.PING:
            model = self.faults.wrong_model.get(s.id, s.get(T.MODEL_NUMBER))
            return self._status(s, 0, P.u16(model) + bytes([s.get(T.FIRMWARE_VERSION)]))
        if inst == P.READ:
            return self._read_reply(s, P.from_bytes(prm[0:2]), P.from_bytes(prm[2:4]))
        if inst in (P.WRITE, P.REG_WRITE):
            addr, data = P.from_bytes(prm[0:2]), bytes(prm[2:])
            if inst == P.REG_WRITE:
                s.registered = (addr, data)
                s.put(T.REGISTERED_INSTRUCTION, 1)
                return self._status(s)
            return self._status(s, self._write(s, addr, data))
        if inst == P.ACTION:
            if s.registered:
                self._write(s, *s.registered)
                s.registered = None
                s.put(T.REGISTERED_INSTRUCTION, 0)
            return None
        if inst == P.REBOOT:
            self._reboot(s)
            return self._status(s)
        return self._status(s, P.ERR_INSTRUCTION)

    def _sync_write(self, prm: bytes) -> None:
        addr, size = P.from_bytes(prm[0:2]), P.from_bytes(prm[2:4])
        for k in range(4, len(prm) - size + 1, size + 1):
            if s := self._present(prm[k]):
                self._write(s, addr, bytes(prm[k + 1 : k + 1 + size]))

    def _write(self, s: Servo, addr: int, data: bytes) -> int:
        """Apply a write the way an X-series servo does; returns the status error number (0 = ok)."""
        fields = {f.address: f for f in P.table_fields().values()}
        f = fields.get(addr)
        if f is None or not f.writable or len(data) != f.size:
            return P.ERR_ACCESS if f is not None and not f.writable else P.ERR_DATA_LENGTH
        if f.eeprom and s.torque:
            return P.ERR_ACCESS
        value = P.from_bytes(data, f.signed)
        expired = s.get(T.BUS_WATCHDOG) == P.BUS_WATCHDOG_EXPIRED
        if f in _GOALS and expired:
            return P.ERR_DATA_RANGE  # goals are read-only after a Bus Watchdog expiry, until 98 is cleared
        if f is T.BUS_WATCHDOG and not (0 <= value <= P.BUS_WATCHDOG_MAX and (value == 0 or not expired)):
            return P.ERR_DATA_RANGE  # 0 clears an expiry (the only documented way), 1..127 arms
        if f is T.GOAL_POSITION:
            ok = s.get(T.OPERATING_MODE) == 4 or s.get(T.MIN_POSITION_LIMIT) <= value <= s.get(T.MAX_POSITION_LIMIT)
            rad = (
                self.calib.to_radians(self.ids.index(s.id), value)
                if s.id in self.ids
                else (self.calib.object_to_radians(value))
            )
            self.goal_log.append(GoalRecord(time.monotonic() - self._t0, s.id, value, rad, ok))
            self._goals_received[s.id] = self._goals_received.get(s.id, 0) + 1
            if not ok:
                return P.ERR_DATA_LIMIT
        if f is T.TORQUE_ENABLE and value and s.hw_error:
            return P.ERR_RESULT_FAIL  # a servo in error refuses torque until rebooted
        if f is T.TORQUE_ENABLE:
            self.torque_log.append((time.monotonic(), s.id, bool(value)))
        s.put(f, value)
        return 0
