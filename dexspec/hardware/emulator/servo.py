"""One emulated Dynamixel X-series servo: its control table, as the emulator keeps it and a driver reads it."""

from __future__ import annotations

from dataclasses import dataclass

from dexspec.hardware import protocol as P

T = P.XTable


@dataclass
class GoalRecord:
    time: float
    id: int
    ticks: int
    radians: float
    accepted: bool


class Servo:
    """The control table of one X-series servo."""

    def __init__(self, dxl_id: int, model_number: int):
        self.id = dxl_id
        self.table = bytearray(T.SIZE)
        self._put(T.MODEL_NUMBER, model_number)
        self._put(T.FIRMWARE_VERSION, 46)
        self._put(T.ID, dxl_id)
        self._put(T.BAUD_RATE, 3)  # 1 Mbps
        self._put(T.OPERATING_MODE, 3)  # position control
        self._put(T.TEMPERATURE_LIMIT, 80)
        self._put(T.CURRENT_LIMIT, 1193)
        self._put(T.VELOCITY_LIMIT, 1023)
        self._put(T.MAX_POSITION_LIMIT, P.TICKS_PER_REV - 1)
        self._put(T.MIN_POSITION_LIMIT, 0)
        self._put(T.SHUTDOWN, P.HW_OVERHEATING | P.HW_ELECTRICAL_SHOCK | P.HW_OVERLOAD)
        self._put(T.STATUS_RETURN_LEVEL, 2)
        self._put(T.PRESENT_INPUT_VOLTAGE, 120)
        self._put(T.PRESENT_TEMPERATURE, 32)
        self.registered: tuple[int, bytes] | None = None
        self.silent_until = 0.0
        self.last_instruction = 0.0  # the emulator's clock when an instruction packet last reached this servo
        self.watchdog_expired_at: float | None = None  # when its Bus Watchdog (98) last expired (same clock)

    def _put(self, f: P.Field, value: int) -> None:
        self.table[f.address : f.address + f.size] = P.to_bytes(value, f.size)

    def get(self, f: P.Field) -> int:
        return P.from_bytes(bytes(self.table[f.address : f.address + f.size]), f.signed)

    put = _put

    @property
    def torque(self) -> bool:
        return bool(self.table[T.TORQUE_ENABLE.address])

    def watchdog_due(self, now: float) -> bool:
        """Its Bus Watchdog (98) is armed, torque is on (the only time it watches) and no instruction packet has
        reached it for longer than the register's value x 20 ms."""
        units = self.get(T.BUS_WATCHDOG)
        silent = now - self.last_instruction
        return self.torque and 1 <= units <= P.BUS_WATCHDOG_MAX and silent > units * P.BUS_WATCHDOG_UNIT_S

    @property
    def hw_error(self) -> int:
        return self.table[T.HARDWARE_ERROR_STATUS.address]
