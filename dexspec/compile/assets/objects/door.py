"""A door on a vertical hinge with a flexible pull handle (the paper's door-opening task).

Geometry (object frame, metres): the hinge axis is the object's z axis through the origin; the door leaf extends
along -y from the hinge, its front face (the side the robot stands on) in the plane x = 0. The door opens towards
the robot (-x), so the hinge axis points along -z and the joint angle increases as the door opens; a joint limit at
0 is the door frame's stop, which also holds the door shut against a push.

The handle is what makes the task hard on hardware: a soft loop that bends when it is pulled. Here it is a T: a
stand-off post leaves the front face along -x and carries a horizontal grip bar; the post is two links joined to
the door and to each other by sprung, damped ball joints. The chain is stiff along its axis (a pull is transmitted
to the door through the joint constraints) but compliant sideways and in twist, so the handle bends as the door
swings and the fingers hooking the bar are not dragged sideways by the handle's arc. The hinge's angle is the
state, read as the sensing servo of the real door measures it; a weak spring and damping model the servo's
back-drive resistance.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from dexspec.compile.objects.base import HANDLE_SITE, HINGE, ObjectParts, add_state_hinge

if TYPE_CHECKING:
    from dexspec.schema import Spec

DOOR_WIDTH = 0.36  # hinge to free edge
DOOR_HEIGHT = 0.40
DOOR_THICKNESS = 0.02
HANDLE_FROM_HINGE = 0.24  # y distance of the handle post from the hinge axis
POST_LENGTH = 0.075  # front face to the grip bar's axis
BAR_HALF_LENGTH = 0.12
BAR_RADIUS = 0.009
OPEN_LIMIT = math.radians(100.0)

# Where the assembler puts the object: the front face at x = 0.475 m in front of the arm's base, y = +0.24 so that the
# handle post lies on the arm's plane (y = 0), at the hand's height.
ATTACH_POS = (0.475, HANDLE_FROM_HINGE, 0.30)
OVERVIEW_EYE = (0.05, -0.95, 0.75)  # world frame
OVERVIEW_TARGET = (0.15, 0.05, 0.28)


def build(spec: Spec) -> ObjectParts:
    """Build the door with its frame and handle as a standalone MJCF model."""
    from dm_control import mjcf

    root: Any = mjcf.RootElement(model="door")  # Any: MJCF children are made at runtime
    root.default.geom.condim = 3
    root.default.geom.friction = (1.0, 0.005, 0.0001)
    wood = root.asset.add("material", name="wood", rgba=(0.55, 0.38, 0.22, 1.0))
    rubber = root.asset.add("material", name="rubber", rgba=(0.15, 0.15, 0.15, 1.0))
    metal = root.asset.add("material", name="metal", rgba=(0.6, 0.6, 0.65, 1.0))

    wb = root.worldbody
    # The frame: a jamb on each side and a lintel, fixed to the world; the jamb on the free side is behind the leaf
    # (x > 0), so the leaf rests against nothing when it opens towards the robot.
    half_h = DOOR_HEIGHT / 2
    wb.add(
        "geom", name="jamb_hinge", type="box", size=(0.02, 0.015, half_h + 0.03), pos=(0.03, 0.03, 0.0), material=metal
    )
    wb.add(
        "geom",
        name="jamb_free",
        type="box",
        size=(0.02, 0.015, half_h + 0.03),
        pos=(0.03, -DOOR_WIDTH - 0.03, 0.0),
        material=metal,
    )
    wb.add(
        "geom",
        name="lintel",
        type="box",
        size=(0.02, DOOR_WIDTH / 2 + 0.045, 0.015),
        pos=(0.03, -DOOR_WIDTH / 2, half_h + 0.045),
        material=metal,
    )

    leaf = wb.add("body", name="leaf")
    add_state_hinge(
        leaf,
        (0, 0, -1),
        damping=0.4,
        frictionloss=0.02,
        armature=0.005,
        range=(0.0, OPEN_LIMIT),
        limited=True,
        stiffness=0.15,  # the sensing servo's back-drive spring
    )
    leaf.add(
        "geom",
        name="panel",
        type="box",
        mass=1.5,
        material=wood,
        size=(DOOR_THICKNESS / 2, DOOR_WIDTH / 2, half_h),
        pos=(DOOR_THICKNESS / 2, -DOOR_WIDTH / 2, 0.0),
    )
    leaf.add("site", name="hinge_axis", type="cylinder", size=(0.006, half_h), rgba=(0.2, 0.2, 0.2, 1))

    # Handle: two sprung links along -x from the front face, then the grip bar (along y).
    link_len = POST_LENGTH / 2
    parent = leaf
    pos = (0.0, -HANDLE_FROM_HINGE, 0.0)
    for i in range(2):
        link = parent.add("body", name=f"handle_link{i}", pos=pos)
        link.add("joint", name=f"handle_flex{i}", type="ball", stiffness=0.5, damping=0.02, armature=0.0005)
        link.add(
            "geom",
            name=f"handle_post{i}",
            type="capsule",
            fromto=(0, 0, 0, -link_len, 0, 0),
            size=(0.007,),
            mass=0.02,
            material=rubber,
        )
        parent, pos = link, (-link_len, 0.0, 0.0)
    bar_x = -link_len
    parent.add(
        "geom",
        name="handle_bar",
        type="capsule",
        size=(BAR_RADIUS,),
        mass=0.03,
        material=rubber,
        fromto=(bar_x, -BAR_HALF_LENGTH, 0, bar_x, BAR_HALF_LENGTH, 0),
        friction=(1.2, 0.005, 0.0001),
    )
    parent.add("site", name=HANDLE_SITE, pos=(bar_x, 0, 0), size=(0.006,), rgba=(1, 0.3, 0.1, 1))

    # A view of arm, hand and door from the side (renders use an object's "overview" camera when it has one).
    eye, target = np.array(OVERVIEW_EYE), np.array(OVERVIEW_TARGET)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, (0, 0, 1))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    origin = np.array(ATTACH_POS)
    wb.add("camera", name="overview", pos=eye - origin, xyaxes=(*right, *up), fovy=55)

    return ObjectParts(
        mjcf_root=root,
        joint=HINGE,
        sites={"handle": HANDLE_SITE},
        attach_pos=ATTACH_POS,
        option={},
        max_timestep=0.005,  # the hook on the sprung handle degrades at 10 ms (measured: 17/24 randomized pulls)
        angle_range=(0.0, OPEN_LIMIT),
    )
