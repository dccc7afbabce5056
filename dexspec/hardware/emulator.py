"""A D'Claw on a virtual serial port: Dynamixel Protocol 2.0 servos backed by a physics model of the spec.

The emulator opens a pty (`link.PtyLink`); the driver (``dynamixel_sdk``, unmodified) opens its slave end like a
USB2Dynamixel adapter. A thread answers ping, read, write, reg-write/action, sync read/write, bulk read and reboot
with status packets, as the servos of ``spec.hardware`` would (finger ids + the object station servo), and
advances the plant (`physics.py`) by the wall-clock time between packets (``lockstep_dt`` instead advances a fixed
step per sync read of the present position, i.e. one control tick, so physics does not depend on the host's
timing). It logs every goal position it receives, so tests can prove that nothing outside the limits ever reached a
servo, and it injects the faults of a real bus (`Faults`).

``link="inproc"`` (what ``lockstep=1`` URLs use) replaces the pty and its thread by `link.InProcessLink`: a packet is
answered inside the driver's write, so no reply is ever late because the host is busy. `stop` first handles every
byte still on its way (the final torque-off broadcasts among them) and returns the servos' true final torque state.
"""

from __future__ import annotations

import random
import threading
import time
from typing import TYPE_CHECKING

import numpy as np

from dexspec.hardware import protocol as P
from dexspec.hardware.calibration import Calibration, calibration_of
from dexspec.hardware.faults import Faults
from dexspec.hardware.section import hardware_section
from dexspec.hardware.servo import GoalRecord, Servo

if TYPE_CHECKING:
    from collections.abc import Callable

    from dexspec.schema import Spec

T = P.XTable
_GOALS = (T.GOAL_CURRENT, T.GOAL_VELOCITY, T.GOAL_POSITION)
STALL_CURRENT_UNITS = 2300.0 / P.MA_PER_CURRENT_UNIT  # XM430-W210 at 12 V: 3.0 N m stall torque at 2.3 A


class Emulator:
    """Virtual Dynamixel bus for a spec. Use as a context manager; ``port`` is the device path to open."""

    def __init__(
        self,
        spec: Spec,
        plant: str = "auto",
        faults: Faults | None = None,
        seed: int = 0,
        lockstep_dt: float | None = None,
        q0: np.ndarray | None = None,
        link: str = "pty",
    ):
        from dexspec.hardware.physics import make_plant
        from dexspec.schema.robot_description import describe

        if spec.hardware is None:
            raise ValueError("spec has no hardware section")
        hw = hardware_section(spec)  # object_motor_id: an MJCF object's declared sensor (object.sensors)
        if link not in ("pty", "inproc"):
            raise ValueError(f"emulator link '{link}': expected pty or inproc")
        self.link_kind = link
        self._link = None
        self.spec = spec
        self.joints = describe(spec).joints
        self.ids = list(hw.motor_ids)
        self.object_id = hw.object_motor_id
        self.calib: Calibration = calibration_of(spec)
        model = hw.model_number or P.DEFAULT_MODEL_NUMBER
        self.servos = {i: Servo(i, model) for i in [*self.ids, self.object_id]}
        self.faults = faults or Faults()
        self.rng = random.Random(seed)
        self.lockstep_dt = lockstep_dt
        start = np.array([np.clip(0.0, j.low, j.high) for j in self.joints]) if q0 is None else np.asarray(q0)
        self.plant = make_plant(spec, start, plant)
        for i, sid in enumerate(self.ids):
            ticks = self.calib.to_ticks(i, float(start[i]))
            self.servos[sid].put(T.GOAL_POSITION, ticks)
            # EEPROM position limits = the joint's physical range, as a configured robot has them
            ends = sorted(self.calib.to_ticks(i, x) for x in (self.joints[i].low, self.joints[i].high))
            self.servos[sid].put(T.MIN_POSITION_LIMIT, ends[0])
            self.servos[sid].put(T.MAX_POSITION_LIMIT, ends[1])
        self.servos[self.object_id].put(T.OPERATING_MODE, 4)  # extended position: counts turns
        self.servos[self.object_id].put(T.GOAL_POSITION, P.CENTER_TICK)
        self.goal_log: list[GoalRecord] = []
        self.torque_log: list[tuple[float, int, bool]] = []  # (time.monotonic(), id, on) of every torque write
        self.packets_received = 0
        # moves torque-off joints (kinesthetic demos): (t, q, obj) -> (q, obj)
        self.person: Callable[[float, np.ndarray, float], tuple[np.ndarray, float]] | None = None
        self._lock = threading.RLock()
        self._t_last = time.monotonic()
        self._t0 = self._t_last
        self._sim_time = 0.0
        self._rebooted: set[int] = set()
        self._goals_received: dict[int, int] = {}
        self._profile: np.ndarray | None = None  # the servos' internal trajectory targets (Profile Velocity)
        self._stop = threading.Event()
        self._reader = P.PacketReader()
        self.final_torque: dict[int, bool] | None = None  # set by stop(): what the servos ended in
        self.port = ""
        self._sync_state()

    # ------------------------------------------------------------ lifecycle

    def start(self) -> str:
        """Open the link (`link.PtyLink` or `link.InProcessLink`); returns the port name the driver opens."""
        from dexspec.hardware.link import InProcessLink, PtyLink

        self._link = InProcessLink(self._receive) if self.link_kind == "inproc" else PtyLink(self._receive, self.idle)
        self.port = self._link.name
        return self.port

    def stop(self) -> dict[int, bool]:
        """Handle every byte the host has sent, then stop; returns (and keeps in ``final_torque``) id -> torque on.

        Draining matters: the host's last act is a torque-off broadcast, and an emulator that stopped before reading
        it would report servos still holding torque that a real bus would have switched off (or, worse, hide a
        torque-on that really reached them).
        """
        self._stop.set()  # from here on no reply is sent: nobody listens, and a full pty would block
        if self._link is not None:
            self._link.shutdown()
            self._link = None
        if self.final_torque is None:
            self.final_torque = self.torque_enabled()
        return self.final_torque

    def __enter__(self) -> Emulator:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # ------------------------------------------------------------ state

    @property
    def sim_time(self) -> float:
        return self._sim_time

    def joint_positions(self) -> np.ndarray:
        with self._lock:
            return self.plant.joint_positions()

    def object_angle(self) -> float:
        with self._lock:
            return self.plant.object_angle()

    def torque_enabled(self) -> dict[int, bool]:
        with self._lock:
            return {i: s.torque for i, s in self.servos.items()}

    def goal_radians(self, dxl_id: int) -> float:
        i = self.ids.index(dxl_id)
        return self.calib.to_radians(i, self.servos[dxl_id].get(T.GOAL_POSITION))

    def _advance(self, dt: float) -> None:
        goals = np.array([self.goal_radians(i) for i in self.ids])
        torque = np.array([self.servos[i].torque for i in self.ids])
        obj = self.servos[self.object_id]
        obj_goal = self.calib.object_to_radians(obj.get(T.GOAL_POSITION))
        # Profile Velocity (0 = unlimited): the servo's own trajectory generator walks its internal target to the
        # goal at that speed, whatever the goal jumps by
        units = np.array([self.servos[i].get(T.PROFILE_VELOCITY) for i in self.ids], dtype=float)
        speed = np.where(units > 0, units * P.RAD_S_PER_VELOCITY_UNIT, np.inf)
        q = self.plant.joint_positions()
        if self._profile is None:
            self._profile = q.copy()
        step = np.clip(goals - self._profile, -speed * dt, speed * dt)
        self._profile = np.where(torque, self._profile + step, q)
        self.plant.advance(dt, self._profile, torque, obj_goal, obj.torque)
        self._sim_time += dt
        if self.person is not None:
            q, a = self.person(self._sim_time, self.plant.joint_positions(), self.plant.object_angle())
            free = ~torque
            if free.any():
                self.plant.set_joint_positions(np.where(free, q, self.plant.joint_positions()))
            if not obj.torque:
                self.plant.set_object_angle(a)
        self._sync_state()

    def clock(self) -> float:
        """The servos' clock for the Bus Watchdog: ``time.monotonic()``, or the emulated time in lockstep (where
        time advances one control tick per state read, so a busy host can never starve a servo of packets)."""
        return self._sim_time if self.lockstep_dt is not None else time.monotonic()

    def idle(self) -> None:
        """Called by the pty's thread while no bytes arrive: a servo's Bus Watchdog expires on its own timer, also
        when the host has died and nothing will ever arrive again."""
        with self._lock:
            if any(s.watchdog_due(self.clock()) for s in self.servos.values()):
                self._tick_clock()  # the plant up to now: the servo halts where the joint really is
                self._expire_bus_watchdogs()

    def _expire_bus_watchdogs(self) -> None:
        """Per the X-series e-manual: the servo stops where it is (goal := present position, no profile), Bus Watchdog
        reads -1, goal writes are refused with a range error until 0 is written; torque stays on."""
        now = self.clock()
        for s in self.servos.values():
            if not s.watchdog_due(now):
                continue
            s.watchdog_expired_at = s.last_instruction + s.get(T.BUS_WATCHDOG) * P.BUS_WATCHDOG_UNIT_S
            if s.id in self.ids:
                i = self.ids.index(s.id)
                q = float(self.plant.joint_positions()[i])
                s.put(T.GOAL_POSITION, self.calib.to_ticks(i, q))
                if self._profile is not None:
                    self._profile[i] = q
            else:
                s.put(T.GOAL_POSITION, s.get(T.PRESENT_POSITION))
            s.put(T.BUS_WATCHDOG, P.BUS_WATCHDOG_EXPIRED)

    def bus_watchdogs(self) -> dict[int, int]:
        """id -> Bus Watchdog (98) register: 0 off, 1..127 armed (x 20 ms), -1 expired (the servo halted)."""
        with self._lock:
            return {i: s.get(T.BUS_WATCHDOG) for i, s in self.servos.items()}

    def _tick_clock(self) -> None:
        now = time.monotonic()
        dt, self._t_last = now - self._t_last, now
        if self.lockstep_dt is None:
            self._advance(min(dt, 0.5))

    def _sync_state(self) -> None:
        """Write the plant's state and the injected faults into the servos' present-value registers."""
        q = self.plant.joint_positions()
        qd = self.plant.joint_velocities()
        eff = self.plant.joint_efforts()
        f = self.faults
        for i, sid in enumerate(self.ids):
            s = self.servos[sid]
            s.put(T.PRESENT_POSITION, self.calib.to_ticks(i, q[i] + f.position_bias.get(sid, 0.0)))
            s.put(T.PRESENT_VELOCITY, int(round(qd[i] / P.RAD_S_PER_VELOCITY_UNIT * self.calib.sign(i))))
            cur = eff[i] * STALL_CURRENT_UNITS if s.torque else 0.0
            s.put(T.PRESENT_CURRENT, int(round(cur)))
            s.put(T.MOVING, int(abs(qd[i]) > 0.02))
        obj = self.servos[self.object_id]
        obj.put(T.PRESENT_POSITION, self.calib.object_to_ticks(self.plant.object_angle()))
        for sid, s in self.servos.items():
            bits = s.hw_error
            if sid in f.overload_ids:
                bits |= P.HW_OVERLOAD
                s.put(T.PRESENT_CURRENT, int(STALL_CURRENT_UNITS))
            if sid in f.overheat_ids:
                bits |= P.HW_OVERHEATING
                s.put(T.PRESENT_TEMPERATURE, 85)
            if bits != s.hw_error:
                s.put(T.HARDWARE_ERROR_STATUS, bits)
            if bits & s.get(T.SHUTDOWN):
                s.put(T.TORQUE_ENABLE, 0)
            if (
                sid in f.reboot_ids
                and sid not in self._rebooted
                and s.torque
                and (self._goals_received.get(sid, 0) >= f.reboot_after_goals)
            ):
                self._rebooted.add(sid)
                self._reboot(s)

    def _reboot(self, s: Servo) -> None:
        """Power-cycle: RAM reset (torque off, errors cleared), goal = present; silent for a few ms."""
        present = s.get(T.PRESENT_POSITION)
        s.put(T.TORQUE_ENABLE, 0)
        s.put(T.HARDWARE_ERROR_STATUS, 0)
        s.put(T.GOAL_POSITION, present)
        s.put(T.PRESENT_TEMPERATURE, 32)
        s.put(T.BUS_WATCHDOG, 0)
        s.registered = None
        s.silent_until = time.monotonic() + 0.005

    # ------------------------------------------------------------ serving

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
