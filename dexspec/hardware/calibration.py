"""Servo ticks <-> joint radians, per joint, from ``spec.hardware.calibration``.

``radians = scale * (ticks - 2048) * 2 pi / 4096 + offset``: ``scale`` (default 1) carries the mounting direction
(-1 for a mirrored servo) and any gearing, ``offset`` (default 0) the angle of the joint when the horn is centred.
The object servo has no calibration entry: it reads 0 rad at tick 2048 and counts turns (extended position mode),
so a valve turned past 180 deg reads more than pi rather than wrapping.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from dexspec.hardware import protocol as P
from dexspec.hardware.section import hardware_section, object_scale

if TYPE_CHECKING:
    from dexspec.schema import Spec


@dataclass(frozen=True)
class Calibration:
    scale: np.ndarray  # (n,)
    offset: np.ndarray  # (n,)

    def to_radians(self, i: int, ticks: int) -> float:
        return float(self.scale[i] * (ticks - P.CENTER_TICK) * P.RAD_PER_TICK + self.offset[i])

    def to_ticks(self, i: int, radians: float) -> int:
        return int(round((radians - self.offset[i]) / (self.scale[i] * P.RAD_PER_TICK) + P.CENTER_TICK))

    def sign(self, i: int) -> float:
        return 1.0 if self.scale[i] >= 0 else -1.0

    def all_to_radians(self, ticks: np.ndarray) -> np.ndarray:
        return self.scale * (np.asarray(ticks, dtype=float) - P.CENTER_TICK) * P.RAD_PER_TICK + self.offset

    def all_to_ticks(self, radians: np.ndarray) -> np.ndarray:
        t = (np.asarray(radians, dtype=float) - self.offset) / (self.scale * P.RAD_PER_TICK) + P.CENTER_TICK
        return np.round(t).astype(np.int64)

    def velocity_to_rad_s(self, units: np.ndarray) -> np.ndarray:
        return np.asarray(units, dtype=float) * P.RAD_S_PER_VELOCITY_UNIT * self.scale

    object_scale: float = 1.0  # the object state per servo radian: a slide's metres_per_rad, 1 for a hinge

    def object_to_radians(self, ticks: int) -> float:
        """The object servo's reading in its joint's unit (radians; metres for a slide's pinion)."""
        return float((ticks - P.CENTER_TICK) * P.RAD_PER_TICK * self.object_scale)

    def object_to_ticks(self, radians: float) -> int:
        return int(round(radians / (P.RAD_PER_TICK * self.object_scale) + P.CENTER_TICK))


def calibration_of(spec: Spec) -> Calibration:
    """The spec's calibration, checked against the number of finger servos (clear error when it does not match)."""
    hw = hardware_section(spec)
    n = len(hw.motor_ids)
    cal = hw.calibration
    scale = np.ones(n) if cal.scale is None else np.asarray(cal.scale, dtype=float)
    offset = np.zeros(n) if cal.offset is None else np.asarray(cal.offset, dtype=float)
    for name, arr in (("scale", scale), ("offset", offset)):
        if arr.shape != (n,):
            raise ValueError(f"hardware.calibration.{name}: expected {n} values (one per motor id), got {arr.size}")
    if np.any(scale == 0):
        raise ValueError("hardware.calibration.scale: a scale of 0 maps every tick to the same angle")
    return Calibration(scale, offset, object_scale(spec))
