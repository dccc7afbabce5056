"""The Allegro hand (v4, right hand): four fingers, 16 joints, position servos, mounted palm-down over the object.

Hand frame (the robot root, at the palm's centre): x points from the wrist to the knuckles, y to the thumb's side,
z out of the back of the hand, so the palm faces -z. Index, middle and ring fingers sit on the knuckle line at
y = +SPACING, 0, -SPACING; each has an abduction joint ``j0`` about the palm normal, then three flexion joints
``j1..j3`` about the finger's lateral axis (positive curls the tip down, towards the palm side). Link lengths are
the Allegro v4's: 54 mm proximal, 38.4 mm middle, 44 mm distal including the tip's 12 mm sphere. The thumb leaves the
palm's thumb side near the wrist: ``j0`` rolls it about the hand's long axis from the palm's plane down under the palm
(opposition), ``j1`` swings it forwards towards the fingers, ``j2``/``j3`` curl it.

Servo model: the Allegro's own joint-space PD (gain ``KP``, damping ``KD``) through position-mode general actuators,
force limit ``MAX_TORQUE`` (~0.7 N m of the hand's geared DC motors), armature for the reflected rotor inertia. The
hand's geoms collide with the object and the floor but not with each other (cheap contacts; the fingers are spread
far enough apart by their ranges that this is not visible in practice).

Mounting: the palm is ``MOUNT_HEIGHT`` above the floor with the knuckle line ``KNUCKLE_X`` behind the valve's axis,
so that half-curled fingers put their tips on the spokes' tops and the thumb opposes them across the hub.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from dexspec.compile.robots.base import RobotParts, position_servo_hand
from dexspec.schema.catalog import ROBOTS

if TYPE_CHECKING:
    from dexspec.schema import Spec

PALM_LENGTH = 0.095  # m, wrist edge to knuckle line
PALM_WIDTH = 0.095
PALM_THICKNESS = 0.02
SPACING = 0.0435  # m, between neighbouring fingers' knuckles
LINK0 = 0.0164  # abduction block
LINK1 = 0.054  # proximal
LINK2 = 0.0384  # middle
LINK3 = 0.0267  # distal, without the tip
TIP_RADIUS = 0.012
THUMB_LINKS = (0.0177, 0.0514, 0.0423)  # rotator block, proximal, distal (tip sphere after it)
KP = 3.0  # N m / rad
KD = 0.1  # N m s / rad
MAX_TORQUE = 0.7  # N m
MAX_VELOCITY = 5.0  # rad/s
ARMATURE = 0.002  # kg m^2
JOINT_DAMPING = 0.03
FRICTIONLOSS = 0.003
FINGER_POSE = (0.0, 0.75, 0.6, 0.4)
THUMB_POSE = (1.2, 0.3, 0.3, 0.3)
MOUNT_HEIGHT = 0.17  # m, palm centre above the floor
KNUCKLE_X = -0.005  # m, knuckle line relative to the object's axis (palm centre is PALM_LENGTH / 2 behind it)

FINGERS = ("index", "middle", "ring")
BLACK, WHITE = (0.12, 0.12, 0.12, 1.0), (0.92, 0.92, 0.92, 1.0)  # links, fingertips
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1  # collide with the world (contype 1) but not with each other


def _quat_axis(axis: tuple[float, float, float], angle: float) -> tuple[float, float, float, float]:
    s = math.sin(angle / 2)
    return (math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def _link(body, name: str, length: float, radius: float, mass: float, rgba) -> None:
    body.add(
        "geom",
        name=name,
        type="capsule",
        size=(radius,),
        fromto=(0.004, 0, 0, length - 0.004, 0, 0),
        mass=mass,
        rgba=rgba,
    )


def _tip(distal, finger: str, length: float) -> None:
    """The fingertip sphere just past the distal link's end (``length``), with the site scripts and renders track."""
    x = length + 0.005
    distal.add(
        "geom",
        name=f"{finger}_tip",
        type="sphere",
        size=(TIP_RADIUS,),
        pos=(x, 0, 0),
        mass=0.01,
        rgba=WHITE,
        friction=(1.0, 0.01, 0.0005),
    )
    distal.add("site", name=f"{finger}_tip_site", pos=(x, 0, 0), size=(0.004,), rgba=(1, 1, 0, 1))


def _finger(palm, name: str, y: float, ranges: dict[str, tuple[float, float]]) -> None:
    base = palm.add("body", name=f"{name}_base", pos=(PALM_LENGTH / 2, y, 0.0))
    base.add("joint", name=f"{name}_j0", axis=(0, 0, 1), range=ranges[f"{name}_j0"])
    base.add(
        "geom",
        name=f"{name}_block",
        type="box",
        size=(LINK0 / 2, 0.012, 0.012),
        pos=(LINK0 / 2, 0, 0),
        mass=0.01,
        rgba=BLACK,
    )
    prox = base.add("body", name=f"{name}_proximal", pos=(LINK0, 0, 0))
    prox.add("joint", name=f"{name}_j1", axis=(0, 1, 0), range=ranges[f"{name}_j1"])
    _link(prox, f"{name}_l1", LINK1, 0.012, 0.065, BLACK)
    mid = prox.add("body", name=f"{name}_middle", pos=(LINK1, 0, 0))
    mid.add("joint", name=f"{name}_j2", axis=(0, 1, 0), range=ranges[f"{name}_j2"])
    _link(mid, f"{name}_l2", LINK2, 0.011, 0.035, BLACK)
    dist = mid.add("body", name=f"{name}_distal", pos=(LINK2, 0, 0))
    dist.add("joint", name=f"{name}_j3", axis=(0, 1, 0), range=ranges[f"{name}_j3"])
    _link(dist, f"{name}_l3", LINK3, 0.011, 0.02, BLACK)
    _tip(dist, name, LINK3)


def _thumb(palm, ranges: dict[str, tuple[float, float]]) -> None:
    # Local frame: x along the thumb (initially the hand's +y), y = hand -x, z = hand +z.
    base = palm.add(
        "body",
        name="thumb_base",
        pos=(-0.01, PALM_WIDTH / 2 - 0.01, -PALM_THICKNESS / 2),
        quat=_quat_axis((0, 0, 1), math.pi / 2),
    )
    base.add("joint", name="thumb_j0", axis=(0, 1, 0), range=ranges["thumb_j0"])
    base.add(
        "geom", name="thumb_block", type="box", size=(0.012, 0.012, 0.012), pos=(0.01, 0, 0), mass=0.02, rgba=BLACK
    )
    l0, l1, l2 = THUMB_LINKS
    rot = base.add("body", name="thumb_rotator", pos=(0.012, 0, 0))
    rot.add("joint", name="thumb_j1", axis=(0, 0, -1), range=ranges["thumb_j1"])
    _link(rot, "thumb_l1", l0 + 0.008, 0.012, 0.02, BLACK)
    prox = rot.add("body", name="thumb_proximal", pos=(l0 + 0.008, 0, 0))
    prox.add("joint", name="thumb_j2", axis=(0, 1, 0), range=ranges["thumb_j2"])
    _link(prox, "thumb_l2", l1, 0.012, 0.06, BLACK)
    dist = prox.add("body", name="thumb_distal", pos=(l1, 0, 0))
    dist.add("joint", name="thumb_j3", axis=(0, 1, 0), range=ranges["thumb_j3"])
    _link(dist, "thumb_l3", l2, 0.011, 0.035, BLACK)
    _tip(dist, "thumb", l2)


def build(spec: Spec) -> RobotParts:
    """The hand's MJCF; its root frame is the palm centre, palm facing -z, fingers along +x."""
    from dm_control import mjcf

    info = ROBOTS["allegro"]
    ranges = {j.name: (j.low, j.high) for j in info.joints}
    root: Any = mjcf.RootElement(model="allegro")  # Any: MJCF children are made at runtime
    root.compiler.angle = "radian"
    root.default.joint.type = "hinge"
    root.default.joint.damping = JOINT_DAMPING
    root.default.joint.armature = ARMATURE
    root.default.joint.frictionloss = FRICTIONLOSS
    root.default.joint.limited = True
    root.default.geom.condim = 3
    root.default.geom.friction = (1.0, 0.01, 0.0005)
    root.default.geom.contype = ROBOT_CONTYPE
    root.default.geom.conaffinity = ROBOT_CONAFFINITY

    palm = root.worldbody.add("body", name="palm")
    palm.add(
        "geom",
        name="palm",
        type="box",
        size=(PALM_LENGTH / 2, PALM_WIDTH / 2, PALM_THICKNESS / 2),
        mass=0.4,
        rgba=(0.12, 0.12, 0.12, 1.0),
    )
    palm.add(
        "geom",
        name="wrist_mount",
        type="cylinder",
        size=(0.03, 0.04),
        pos=(-PALM_LENGTH / 2 - 0.02, 0, 0.03),
        quat=_quat_axis((0, 1, 0), math.pi / 2),
        rgba=(0.5, 0.5, 0.55, 1.0),
        contype=0,
        conaffinity=0,
    )
    palm.add("site", name="palm_site", pos=(0, 0, -PALM_THICKNESS / 2), size=(0.005,), rgba=(0, 0, 0, 0))
    for i, finger in enumerate(FINGERS):
        _finger(palm, finger, SPACING * (1 - i), ranges)
    _thumb(palm, ranges)

    return position_servo_hand(
        root,
        spec,
        info.joints,
        (KP, KD, MAX_TORQUE, MAX_VELOCITY),
        np.array(FINGER_POSE * 3 + THUMB_POSE),
        fingertip_sites=tuple(f"{f}_tip_site" for f in (*FINGERS, "thumb")),
        sites={"palm": "palm_site"},
        attach_pos=(KNUCKLE_X - PALM_LENGTH / 2, 0.0, MOUNT_HEIGHT),
    )
