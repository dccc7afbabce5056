"""The valve station: a spoked valve on a vertical hinge with the damping and friction of a real bearing.

The hinge (joint ``"hinge"``) is the sensing servo: angle 0 puts spoke ``k`` at azimuth ``spoke_offset + 2 pi k / n``
(between two D'Claw fingers, so a reset starts free of contact), positive angles turn the valve counter-clockwise
seen from above. ``material: rigid`` gives box-shaped spokes (fins, 4 cm tall so a finger tip keeps contact while
its base joint swings it upwards); ``material: foam`` gives deformable spokes, each a small trilinear MuJoCo flex
block pinned to the hub (see ``foam.py``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from dexspec.compile.objects.base import HINGE, ObjectParts, add_state_hinge

if TYPE_CHECKING:
    from dexspec.schema import Spec

SPOKE_LENGTH = 0.11  # m, hinge axis -> spoke end
SPOKE_HALF_HEIGHT = 0.02
SPOKE_HALF_THICKNESS = 0.007
SPOKE_CENTRE_HEIGHT = 0.04  # m above the floor
HUB_RADIUS = 0.02
DAMPING = 0.02  # N m s / rad
FRICTIONLOSS = 0.004  # N m
ARMATURE = 5e-4  # kg m^2
SPOKE_MASS = 0.02  # kg


def spoke_offset(n_spokes: int) -> float:
    """Azimuth of spoke 0 at valve angle 0: halfway between the first two of the claw's fingers at 0 and 120 deg."""
    return math.pi / 3.0 if n_spokes == 3 else math.pi / n_spokes


def build(spec: Spec) -> ObjectParts:
    """The valve's MJCF (rigid or foam), its root frame on the floor at the hinge axis."""
    from dm_control import mjcf

    from dexspec.schema.bodies import Valve

    valve = spec.object
    assert isinstance(valve, Valve), "model.build picks this builder for object.type 'valve' only"
    n = valve.spokes
    root: Any = mjcf.RootElement(model="valve")  # Any: MJCF children are made at runtime
    root.worldbody.add(
        "geom",
        name="post",
        type="cylinder",
        size=(0.03, 0.008),
        pos=(0, 0, 0.008),
        rgba=(0.35, 0.35, 0.35, 1),
        contype=0,
        conaffinity=0,
    )
    rotor = root.worldbody.add("body", name="rotor", pos=(0, 0, SPOKE_CENTRE_HEIGHT))
    add_state_hinge(rotor, (0, 0, 1), damping=DAMPING, frictionloss=FRICTIONLOSS, armature=ARMATURE)
    rotor.add(
        "geom",
        name="hub",
        type="cylinder",
        size=(HUB_RADIUS, SPOKE_HALF_HEIGHT),
        rgba=(0.8, 0.8, 0.8, 1),
        mass=0.02,
        contype=0,
        conaffinity=0,
    )
    rotor.add("site", name="marker", pos=(HUB_RADIUS, 0, SPOKE_HALF_HEIGHT), size=(0.005,), rgba=(1, 0, 0, 1))
    option: dict[str, str] = {}
    max_timestep = 0.01  # s: fingertip-fin contacts penetrate < 0.2 mm at this step
    if valve.material == "foam":
        from dexspec.compile.assets.objects.foam import add_foam_spokes

        option, max_timestep = add_foam_spokes(root, rotor, n, spoke_offset(n))
    else:
        for k in range(n):
            a = spoke_offset(n) + 2 * math.pi * k / n
            half = (SPOKE_LENGTH - HUB_RADIUS) / 2
            r = HUB_RADIUS + half
            rotor.add(
                "geom",
                name=f"spoke{k}",
                type="box",
                size=(half, SPOKE_HALF_THICKNESS, SPOKE_HALF_HEIGHT),
                pos=(r * math.cos(a), r * math.sin(a), 0),
                euler=(0, 0, a),
                mass=SPOKE_MASS,
                condim=3,
                friction=(0.9, 0.01, 0.0005),
                rgba=(0.1, 0.5, 0.9, 1) if k else (0.9, 0.2, 0.2, 1),
            )
    return ObjectParts(
        mjcf_root=root,
        joint=HINGE,
        sites={"marker": "marker"},
        option=option,
        max_timestep=max_timestep,
        angle_range=(-math.pi, math.pi),
    )
