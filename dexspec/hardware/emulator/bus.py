"""A D'Claw on a virtual serial port: Dynamixel Protocol 2.0 servos backed by a physics model of the spec.

The emulator opens a pty (`link.PtyLink`); the driver (``dynamixel_sdk``, unmodified) opens its slave end like a
USB2Dynamixel adapter. A thread answers ping, read, write, reg-write/action, sync read/write, bulk read and reboot
with status packets (`packets.ServoBus`), as the servos of ``spec.hardware`` would (finger ids + the object station
servo), and advances the plant (`physics.py`) by the wall-clock time between packets (``lockstep_dt`` instead
advances a fixed step per sync read of the present position, i.e. one control tick, so physics does not depend on
the host's timing). It logs every goal position it receives, so tests can prove that nothing outside the limits
ever reached a servo, and it injects the faults of a real bus (`Faults`).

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
from dexspec.hardware.emulator.link import InProcessLink, PtyLink
from dexspec.hardware.emulator.packets import ServoBus
from dexspec.hardware.emulator.physics import make_plant
from dexspec.hardware.emulator.servo import GoalRecord, Servo
from dexspec.hardware.ports import Faults
from dexspec.hardware.section import hardware_section
from dexspec.schema.robot_description import describe

if TYPE_CHECKING:
    from collections.abc import Callable

    from dexspec.schema import Spec

T = P.XTable
STALL_CURRENT_UNITS = 2300.0 / P.MA_PER_CURRENT_UNIT  # XM430-W210 at 12 V: 3.0 N m stall torque at 2.3 A


class Emulator(ServoBus):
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
