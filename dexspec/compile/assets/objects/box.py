"""A rectangular box that spins freely about its long, horizontal axis (x), held between two posts.

Joint ``"hinge"`` (the sensing servo) is the box's roll about +x; the box is wider (y) than tall (z), so it rests
flat at 0 and 180 deg; the claw flips it by pushing the top face sideways.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from dexspec.compile.objects.base import HINGE, ObjectParts, add_state_hinge

if TYPE_CHECKING:
    from dexspec.schema import Spec

AXIS_HEIGHT = 0.039  # m above the floor
HALF_SIZE = (0.08, 0.028, 0.019)  # long axis x, width y, height z
DAMPING = 0.02
FRICTIONLOSS = 0.003
MAX_TIMESTEP = 0.005  # s: rolling over the corners needs finer contact resolution than the valve


def build(spec: Spec) -> ObjectParts:
    """The box station's MJCF, root frame on the floor under the box centre."""
    from dm_control import mjcf

    root: Any = mjcf.RootElement(model="box")  # Any: MJCF children are made at runtime
    for side in (-1, 1):
        x = side * (HALF_SIZE[0] + 0.03)
        root.worldbody.add(
            "geom",
            name=f"post{'lr'[side > 0]}",
            type="box",
            size=(0.01, 0.015, AXIS_HEIGHT / 2),
            pos=(x, 0, AXIS_HEIGHT / 2),
            rgba=(0.35, 0.35, 0.35, 1),
            contype=0,
            conaffinity=0,
        )
    body = root.worldbody.add("body", name="box", pos=(0, 0, AXIS_HEIGHT))
    add_state_hinge(body, (1, 0, 0), damping=DAMPING, frictionloss=FRICTIONLOSS, armature=2e-4)
    body.add(
        "geom",
        name="box",
        type="box",
        size=HALF_SIZE,
        mass=0.08,
        condim=3,
        friction=(1.0, 0.01, 0.0005),
        rgba=(0.85, 0.6, 0.2, 1),
    )
    body.add(
        "geom",
        name="axle",
        type="cylinder",
        size=(0.006, HALF_SIZE[0] + 0.03),
        euler=(0, math.pi / 2, 0),
        rgba=(0.6, 0.6, 0.6, 1),
        contype=0,
        conaffinity=0,
        mass=0.005,
    )
    body.add("site", name="top", pos=(0, 0, HALF_SIZE[2]), size=(0.005,), rgba=(1, 0, 0, 1))
    return ObjectParts(
        mjcf_root=root, joint=HINGE, sites={"top": "top"}, angle_range=(-math.pi, math.pi), max_timestep=MAX_TIMESTEP
    )
