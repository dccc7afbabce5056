"""The D'Claw's Dynamixel bus through ROBOTIS' `dynamixel_sdk` (Protocol 2.0): the only code that touches the port.

One control step costs two bus transactions: a sync write of the finger goal positions (no reply) and one sync
read of the 21-byte block Present Current (126) .. Present Temperature (146) from every servo, object included;
Hardware Error Status (70) is polled with a second sync read. Every transaction goes through one lock, so the
watchdog thread can cut torque between the control loop's retries, and records when the bus last answered
(``last_reply``) and since when it has been failing (``failing_since``), which is what the watchdog watches.

The bus also enforces the safety layer's latch: no torque-on packet is written while a stop is latched
(``torque_guard``, checked under ``arm_lock``), and a bus that has enabled torque confirms torque off when it closes.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from dexspec.core.task import TaskError
from dexspec.hardware import protocol as P
from dexspec.hardware.calibration import Calibration, calibration_of
from dexspec.hardware.driver.sdk import make_packet_handler, make_port_handler
from dexspec.hardware.section import hardware_section

if TYPE_CHECKING:
    from dynamixel_sdk import PortHandler, Protocol2PacketHandler

    from dexspec.schema import Spec

T = P.XTable
_BLOCK_START = T.PRESENT_CURRENT.address
_BLOCK_SIZE = T.PRESENT_TEMPERATURE.address + 1 - _BLOCK_START  # 21 bytes


def bus_watchdog_units(timeout_s: float) -> int:
    """Bus Watchdog (98) value for ``hardware.safety.watchdog_timeout``: rounded up to the register's 20 ms unit,
    within its 1..127 (20 ms .. 2.54 s)."""
    units = math.ceil(round(timeout_s / P.BUS_WATCHDOG_UNIT_S, 6))
    return min(max(units, 1), P.BUS_WATCHDOG_MAX)


class BusError(TaskError):
    """The port cannot be used (missing device, permission, busy); the message says what to check."""


@dataclass
class Reading:
    """One sync read of every servo. Missing servos leave NaN and are listed in ``missing``."""

    time: float
    positions: np.ndarray  # (n,) joint radians, calibrated
    velocities: np.ndarray  # (n,) rad/s
    currents_ma: np.ndarray  # (n,)
    temperatures_c: np.ndarray  # (n,)
    object_angle: float  # rad, nan if the object servo did not answer
    missing: list[int]

    @property
    def ok(self) -> bool:
        return not self.missing


class DynamixelBus:
    """Finger servos (``motor_ids``, catalogue joint order) and the object servo of one spec."""

    def __init__(self, spec: Spec, port: str | None = None, latency_ms: float | None = None):
        if spec.hardware is None:
            raise BusError("spec has no 'hardware' section (port, baud, motor ids)")
        hw = hardware_section(spec)  # object_motor_id: an MJCF object's declared sensor (object.sensors)
        self.port_name = port or hw.port
        self.baud = hw.baud
        self.ids = list(hw.motor_ids)
        self.object_id = hw.object_motor_id
        self.all_ids = [*self.ids, self.object_id]
        self.calib: Calibration = calibration_of(spec)
        self.latency_ms = latency_ms if latency_ms is not None else 16.0
        self.lock = threading.RLock()
        self.last_reply = 0.0
        self.failing_since: float | None = None
        self.transactions = 0
        self.torque_flags: dict[int, bool] = {}
        # checked before every torque-on packet (each retry too); raises while a safety stop is latched (`SafetyLayer`)
        self.torque_guard: Callable[[], None] | None = None
        self.armed = False  # a torque-on was sent: close() then confirms torque off (the preflight stays read-only)
        # held while the latch is checked and a torque-on packet written, and by the watchdog while it trips: a
        # torque-on is either on the wire before the trip's broadcast or never sent
        self.arm_lock = threading.Lock()
        self._arming = False
        self.failures = 0
        self.bus_watchdog_units = bus_watchdog_units(hardware_section(spec).safety.watchdog_timeout)
        self._port: PortHandler | None = None  # set by open() with the handler, cleared by close()
        self._ph: Protocol2PacketHandler | None = None

    # ------------------------------------------------------------ port

    def open(self) -> None:
        port = make_port_handler(self.port_name, self.latency_ms)
        try:
            opened = port.openPort() and port.setBaudRate(self.baud)
        except Exception as exc:  # pyserial raises SerialException/OSError subclasses
            raise BusError(f"cannot open port {self.port_name}: {exc}") from None
        if not opened:
            raise BusError(f"cannot open port {self.port_name} at {self.baud} baud (unsupported baud rate?)")
        self._port, self._ph = port, make_packet_handler(self)
        self.last_reply = time.monotonic()

    def close(self) -> None:
        """Close the port; a bus that ever enabled torque first turns it off on every servo, confirmed by a read.

        Whatever path leads here (end of a run, a safety stop, an exception), the robot is left limp: such a bus is
        never closed while a servo it can reach still reports torque on. A bus that never enabled torque (the
        preflight) closes without writing anything.
        """
        if self._port is not None:
            if self.armed:
                self.confirm_torque_off()
            with self.lock:
                self._port.closePort()
            self._port = None

    def _sdk(self) -> tuple[PortHandler, Protocol2PacketHandler]:
        """The open port and its packet handler; a bus used before open() (or after close()) says so."""
        if self._port is None or self._ph is None:
            raise BusError(f"bus on {self.port_name} is not open: call open() first, or use it in a with block")
        return self._port, self._ph

    def __enter__(self) -> DynamixelBus:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _mark(self, ok: bool) -> None:
        now = time.monotonic()
        self.transactions += 1
        if ok:
            self.last_reply, self.failing_since = now, None
        else:
            self.failures += 1
            if self.failing_since is None:
                self.failing_since = now

    # ------------------------------------------------------------ single-servo instructions

    def ping(self, dxl_id: int) -> int | None:
        """Model number of the servo, or None when it does not answer."""
        from dynamixel_sdk import COMM_SUCCESS

        port, ph = self._sdk()
        with self.lock:
            model, result, _ = ph.ping(port, dxl_id)
        self._mark(result == COMM_SUCCESS)
        if result != COMM_SUCCESS:
            self.drain()  # a late reply must not be taken for the answer to the next request
            return None
        return model

    def read(self, dxl_id: int, field: P.Field) -> int | None:
        from dynamixel_sdk import COMM_SUCCESS

        port, ph = self._sdk()
        reader = {1: ph.read1ByteTxRx, 2: ph.read2ByteTxRx, 4: ph.read4ByteTxRx}[field.size]
        with self.lock:
            value, result, _ = reader(port, dxl_id, field.address)
        self._mark(result == COMM_SUCCESS)
        if result != COMM_SUCCESS:
            self.drain()
            return None
        return P.from_bytes(P.to_bytes(value, field.size), field.signed)

    def write(self, dxl_id: int, field: P.Field, value: int, retries: int = 3) -> bool:
        """Write with status reply; True only if the servo answered without error."""
        arming = field is T.TORQUE_ENABLE and bool(value)
        if arming and self.torque_guard is not None:
            self.torque_guard()  # a latched safety stop: no torque-on reaches any servo
        self.armed |= arming
        ph = self._sdk()[1]
        writer = {1: ph.write1ByteTxRx, 2: ph.write2ByteTxRx, 4: ph.write4ByteTxRx}[field.size]
        self._arming = arming  # every (re)try of this write is checked again as it goes out, see _make_packet_handler
        try:
            return self._write(writer, dxl_id, field, value, retries)
        finally:
            self._arming = False

    def check_before_torque_on(self) -> None:
        """Called by the packet handler with ``arm_lock`` held, right before a torque-on packet is written."""
        if self.torque_guard is not None:
            self.torque_guard()

    def _write(self, writer: Callable, dxl_id: int, field: P.Field, value: int, retries: int) -> bool:
        from dynamixel_sdk import COMM_SUCCESS

        for _ in range(retries):  # a lost reply is retried (writes are idempotent); a servo's refusal is not
            with self.lock:
                result, error = writer(self._sdk()[0], dxl_id, field.address, int(value) & ((1 << 8 * field.size) - 1))
            self._mark(result == COMM_SUCCESS)
            if result == COMM_SUCCESS:
                return (error & 0x7F) == 0
            self.drain()
        return False

    def reboot(self, dxl_id: int) -> bool:
        from dynamixel_sdk import COMM_SUCCESS

        port, ph = self._sdk()
        with self.lock:
            result, _ = ph.reboot(port, dxl_id)
        self._mark(result == COMM_SUCCESS)
        return result == COMM_SUCCESS

    # ------------------------------------------------------------ torque

    def set_torque(self, ids: list[int], on: bool) -> list[int]:
        """Enable/disable torque servo by servo (with replies); returns the ids that did not confirm."""
        return [i for i in ids if not self.write(i, T.TORQUE_ENABLE, int(on))]

    def set_profile_velocity(self, rad_s: float) -> list[int]:
        """Cap every finger servo's own trajectory speed (Profile Velocity, 0.229 rpm units): a second velocity
        limit, inside the servo, that holds even if a goal packet is lost; returns the ids that did not confirm."""
        units = max(1, int(rad_s / P.RAD_S_PER_VELOCITY_UNIT))
        return [i for i in self.ids if not self.write(i, T.PROFILE_VELOCITY, units)]

    def torque_off_all(self) -> None:
        """Emergency stop: broadcast Torque Enable = 0, twice, without waiting for any reply.

        Written straight to the serial device (our own encoder, no lock, no SDK state), so it goes out even while
        the control loop's thread is blocked inside an SDK transaction that waits for a reply that never comes.
        """
        port = self._port
        if port is None or port.ser is None:
            return
        packet = P.encode(P.BROADCAST_ID, P.WRITE, P.u16(T.TORQUE_ENABLE.address) + b"\x00")
        try:
            port.ser.write(packet + packet)
        except Exception:  # noqa: BLE001 - a dead port cannot be stopped through; nothing else to do
            pass

    def arm_bus_watchdog(self, ids: list[int] | None = None) -> list[int]:
        """Clear, then arm every servo's own Bus Watchdog (98), each write confirmed; returns the ids that refused.

        Armed, a servo that hears no instruction packet for ``bus_watchdog_units`` x 20 ms stops where it is, so a
        host that dies without a word (SIGKILL, a pulled USB cable) leaves no finger moving for longer than that.
        """
        units = self.bus_watchdog_units
        ids = self.all_ids if ids is None else ids
        return [i for i in ids if not (self.write(i, T.BUS_WATCHDOG, 0) and self.write(i, T.BUS_WATCHDOG, units))]

    def rearm_bus_watchdog(self) -> None:
        """Two sync writes (0, then the period): clears the expiry the idle time between episodes causes (the servos
        halt while the policy is updated) before the next episode writes goals, which an expired servo refuses."""
        from dynamixel_sdk import GroupSyncWrite

        for value in (0, self.bus_watchdog_units):
            group = GroupSyncWrite(*self._sdk(), T.BUS_WATCHDOG.address, 1)
            for dxl_id in self.all_ids:
                group.addParam(dxl_id, [value])
            with self.lock:
                group.txPacket()

    def abandon_transaction(self) -> None:
        """Forget a transaction a signal interrupted (it never resumes): the SDK's port-busy flag would refuse every
        later packet, its half-read reply would be taken for the answer to the next one, and an interrupted torque-on
        would have the latch refuse the confirmation's own reads."""
        self._arming = False  # an interrupted torque-on: the confirmation's reads must not be checked as one
        port = self._port
        if port is None:
            return
        port.is_using = False
        time.sleep(1e-3 * self.latency_ms)  # the interrupted reply's last bytes arrive, then go
        try:
            if port.ser is not None:
                port.ser.reset_input_buffer()
        except Exception:  # noqa: BLE001 - a dead port: the broadcasts already went out, nothing else to do
            pass

    def confirm_torque_off(self, tries: int = 5) -> bool:
        """Broadcast torque off until every servo reads back torque off (a broadcast can be lost like any packet).

        Returns True once confirmed; False if some servo never answered (dead return line: the broadcasts were
        still sent ``tries`` times, which is all a host can do).
        """
        for _ in range(tries):
            self.torque_off_all()
            self.read_hardware_errors()  # refreshes torque_flags of the servos that answer
            answered = [i for i in self.all_ids if i in self.torque_flags]
            if len(answered) == len(self.all_ids) and not any(self.torque_flags[i] for i in self.all_ids):
                return True
            self.torque_flags.clear()
        return False

    # ------------------------------------------------------------ group transactions

    def write_goals(self, radians: np.ndarray) -> bool:
        """Sync write of all finger goal positions (already clamped by the safety layer)."""
        from dynamixel_sdk import COMM_SUCCESS, GroupSyncWrite

        ticks = self.calib.all_to_ticks(radians)
        group = GroupSyncWrite(*self._sdk(), T.GOAL_POSITION.address, 4)
        for dxl_id, t in zip(self.ids, ticks, strict=True):
            group.addParam(dxl_id, list(P.to_bytes(int(t), 4)))
        with self.lock:
            result = group.txPacket()
        return result == COMM_SUCCESS

    def write_object_goal(self, radians: float) -> bool:
        return self.write(self.object_id, T.GOAL_POSITION, self.calib.object_to_ticks(radians))

    def read_state(self) -> Reading:
        """One sync read of current/velocity/position/temperature of every servo."""
        from dynamixel_sdk import GroupSyncRead

        group = GroupSyncRead(*self._sdk(), _BLOCK_START, _BLOCK_SIZE)
        for dxl_id in self.all_ids:
            group.addParam(dxl_id)
        with self.lock:
            group.txRxPacket()
        n = len(self.ids)
        raw = np.full((n, 4), np.nan)
        missing = []
        obj = float("nan")
        for k, dxl_id in enumerate(self.all_ids):
            block = bytes(group.data_dict.get(dxl_id) or b"")
            if not group.isAvailable(dxl_id, _BLOCK_START, _BLOCK_SIZE) or len(block) != _BLOCK_SIZE:
                missing.append(dxl_id)
                continue
            pos = P.from_bytes(block[6:10], signed=True)
            if dxl_id == self.object_id:
                obj = self.calib.object_to_radians(pos)
                continue
            raw[k] = (
                pos,
                P.from_bytes(block[2:6], signed=True),
                P.from_bytes(block[0:2], signed=True),
                block[_BLOCK_SIZE - 1],
            )
        self._mark(not missing)
        return Reading(
            time=time.monotonic(),
            positions=self.calib.all_to_radians(raw[:, 0]),
            velocities=self.calib.velocity_to_rad_s(raw[:, 1]),
            currents_ma=np.abs(raw[:, 2]) * P.MA_PER_CURRENT_UNIT,
            temperatures_c=raw[:, 3],
            object_angle=obj,
            missing=missing,
        )

    def read_hardware_errors(self) -> dict[int, int]:
        """Hardware Error Status of every servo that answered (id -> bits; 0 = healthy).

        Reads Torque Enable (64) .. Hardware Error Status (70) in one sync read, so ``torque_flags`` also learns
        which servos hold torque: a servo that rebooted by itself shows up there as torque-off.
        """
        from dynamixel_sdk import GroupSyncRead

        start = T.TORQUE_ENABLE.address
        size = T.HARDWARE_ERROR_STATUS.address + 1 - start
        group = GroupSyncRead(*self._sdk(), start, size)
        for dxl_id in self.all_ids:
            group.addParam(dxl_id)
        with self.lock:
            group.txRxPacket()
        out: dict[int, int] = {}
        for i in self.all_ids:
            block = group.data_dict.get(i) or []
            if group.isAvailable(i, start, size) and len(block) == size:
                out[i] = block[size - 1]
                self.torque_flags[i] = bool(block[0])
        self._mark(len(out) == len(self.all_ids))
        return out

    def drain(self) -> None:
        """After a failed transaction: let late replies arrive, then discard them so none is taken for the next."""
        time.sleep(1e-3 * self.latency_ms)
        with self.lock:
            self._sdk()[0].clearPort()
