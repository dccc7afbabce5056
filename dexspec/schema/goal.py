"""The ``goal`` section: a fixed angle, an angle range drawn per episode, a slide's position (range), or a free
object's orientation (``orientation: [w, x, y, z]`` or ``euler: [0, 0, 90deg]``, xyz as the mount's ``euler``).

Left out of the resolved spec while unused, so a fixed-angle spec resolves and hashes as it did before the ranges
existed (old run folders still resume and evaluate).
"""

from __future__ import annotations

import math

from pydantic import Field, SerializerFunctionWrapHandler, model_serializer, model_validator

from dexspec.schema.base import AngleRange, StrictModel
from dexspec.schema.bodies import LengthRange
from dexspec.schema.units import Angle, Length

GOAL_FORMS = ("range", "position", "position_range", "orientation", "euler")  # each replaces the default angle


class Goal(StrictModel):
    """The goal of the state joint: a fixed angle, or (ROBEL's random-goal turn) a range drawn each episode; a
    slide state joint's goal is a position in metres (``position`` or ``position_range``)."""

    angle: Angle = Field(default=3.141592653589793, description="target object angle (valve/box) or door open target")
    range: AngleRange | None = Field(
        default=None, description="a new goal angle each episode, uniform in [low, high] (seeded); replaces angle"
    )
    position: Length | None = Field(default=None, description="target position of a slide state joint, metres")
    position_range: LengthRange | None = Field(
        default=None, description="a new goal position each episode, uniform in [low, high], metres"
    )
    orientation: list[float] | None = Field(
        default=None,
        min_length=4,
        max_length=4,
        description="a free state joint's goal orientation, quaternion w x y z in the station frame (or euler)",
    )
    euler: list[Angle] | None = Field(
        default=None,
        min_length=3,
        max_length=3,
        description="a free state joint's goal orientation, xyz Euler angles (90deg; or orientation)",
    )

    @model_validator(mode="after")
    def _one_goal(self) -> Goal:
        given = [k for k in GOAL_FORMS if getattr(self, k) is not None]
        if "angle" in self.model_fields_set:
            given.insert(0, "angle")
        if len(given) > 1:
            raise ValueError(f"give one goal, got {' and '.join(given)}")
        if self.orientation is not None and not any(self.orientation):
            raise ValueError("orientation: a quaternion w x y z of nonzero length, e.g. [1, 0, 0, 0]")
        return self

    @model_serializer(mode="wrap")
    def _omit_unset_goals(self, handler: SerializerFunctionWrapHandler) -> dict:
        """The new goal forms are left out while unused, so a fixed-angle spec resolves (and hashes) as before."""
        data = handler(self)
        for name in GOAL_FORMS:
            if data.get(name) is None:
                data.pop(name, None)
        if len(data) > 1:  # another goal replaces angle: dumping both would not load back
            data.pop("angle", None)
        return data

    @property
    def is_position(self) -> bool:
        """Whether the goal is a position (metres, a slide joint's) rather than an angle."""
        return self.position is not None or self.position_range is not None

    @property
    def is_orientation(self) -> bool:
        """Whether the goal is an orientation (a free state joint's) rather than a joint position."""
        return self.orientation is not None or self.euler is not None

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """The goal orientation as a unit quaternion w x y z: ``orientation`` normalized, or ``euler`` as MuJoCo
        composes xyz angles (rotating frame: x, then y, then z); the identity when neither is given."""
        if self.orientation is not None:
            w, x, y, z = self.orientation
            n = math.sqrt(w * w + x * x + y * y + z * z)
            return (w / n, x / n, y / n, z / n)
        q = (1.0, 0.0, 0.0, 0.0)
        for axis, angle in enumerate(self.euler or ()):
            half = 0.5 * float(angle)
            r = [math.cos(half), 0.0, 0.0, 0.0]
            r[axis + 1] = math.sin(half)
            q = _multiply(q, (r[0], r[1], r[2], r[3]))
        return q

    @property
    def fixed(self) -> float:
        """The goal of every episode when none is drawn; a drawn goal's range midpoint otherwise."""
        drawn = self.drawn
        if drawn is not None:
            return 0.5 * (drawn[0] + drawn[1])
        return self.position if self.position is not None else self.angle

    @property
    def drawn(self) -> tuple[float, float] | None:
        """(low, high) of the per-episode goal draw, or None for a fixed goal."""
        r = self.range if self.range is not None else self.position_range
        return None if r is None else (float(r.low), float(r.high))


def _multiply(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float, float]:
    """The Hamilton product of two quaternions w x y z (the schema imports no numpy)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )
