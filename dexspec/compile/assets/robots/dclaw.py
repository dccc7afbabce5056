"""The D'Claw: three 3-joint fingers at 120 deg hanging from a plate, Dynamixel-like position servos.

Geometry (our own, close to the ROBEL claw's proportions): finger ``i`` is mounted ``MOUNT_RADIUS`` from the plate
centre at azimuth ``finger_azimuth(i)``. In the finger's frame x points radially outwards, y tangentially
(counter-clockwise seen from above) and z up. The base joint turns about x, so a positive base angle swings the
finger tip counter-clockwise around the object; mid and tip joints turn about the (swung) y axis, so positive angles
curl the tip inwards and up. With all joints at 0 the finger hangs straight down, its tip ``FINGER_LENGTH`` below
the base axis.

Servo model: the robot profile ``catalog.DCLAW_SERVO`` (the one the hardware task reads too: ROBEL's joint ranges
and speed limit, the XM430-W210's torque): a general actuator per joint, PD in position mode (gain ``KP``, damping
``KD``, force limit ``MAX_TORQUE``) whose set point moves towards the goal at most at ``MAX_VELOCITY``, as the servo's
Profile Velocity moves it (``RobotParts.profile_velocity``; the batched task applies it on every physics step);
joint armature for the geared rotor's reflected inertia, some joint damping and friction loss.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from dexspec.compile.robots.base import ROBOT_COLLISION_BITS, RobotParts, position_servo_hand
from dexspec.schema.catalog import DCLAW_DEFAULT_POSE, DCLAW_SERVO, ROBOTS

if TYPE_CHECKING:
    from dexspec.schema import Spec

MOUNT_RADIUS = 0.06  # m, plate centre to the finger's base axis
LINK1 = 0.05  # m, base axis -> mid axis
LINK2 = 0.07  # m, mid axis -> tip axis
LINK3 = 0.08  # m, tip axis -> fingertip centre
TIP_RADIUS = 0.011
FINGER_LENGTH = LINK1 + LINK2 + LINK3
KP = DCLAW_SERVO.kp  # N m / rad (the values and their sources: schema/catalog.py)
KD = DCLAW_SERVO.kd  # N m s / rad
MAX_TORQUE = DCLAW_SERVO.max_torque  # N m
MAX_VELOCITY = DCLAW_SERVO.max_velocity  # rad/s, the joint speed limit = the servos' profile velocity
ARMATURE = 0.004  # kg m^2, XM430 rotor through its 212.6:1 gear train
JOINT_DAMPING = 0.05
FRICTIONLOSS = 0.005
# m, floor -> a straight finger's tip: high enough that a finger folded within ROBEL's mid/tip ranges lifts its tip
# over the valve's spokes (top 6 cm + tip radius), as the real claw's mount does (the old 2 mm could not, in range)
MOUNT_CLEARANCE = 0.03
DEFAULT_POSE = DCLAW_DEFAULT_POSE  # base, mid, tip (schema/catalog.py: the hardware task reads the same pose)


def finger_azimuth(i: int) -> float:
    """Azimuth of finger ``i`` around the plate, radians (finger 0 points along +x)."""
    return 2.0 * math.pi * i / 3.0


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))


def _box(half: tuple[float, float, float], rgba: tuple[float, ...], mass: float) -> dict[str, object]:
    """A finger link's box hanging below its joint axis (the base link's servo bracket)."""
    return {"type": "box", "size": half, "pos": (0, 0, -half[2]), "rgba": rgba, "mass": mass}


def _capsule(radius: float, end: float, rgba: tuple[float, ...], mass: float) -> dict[str, object]:
    """A finger link's capsule along -z, from just below its joint axis down to ``end``."""
    return {"type": "capsule", "size": (radius,), "fromto": (0, 0, -0.012, 0, 0, -end), "rgba": rgba, "mass": mass}


def _finger(parent, i: int, info) -> None:
    a = finger_azimuth(i)
    prefix = f"f{i}"
    mount = parent.add(
        "body",
        name=f"{prefix}_mount",
        pos=(MOUNT_RADIUS * math.cos(a), MOUNT_RADIUS * math.sin(a), 0.0),
        quat=_quat_z(a),
    )
    mount.add(
        "geom",
        name=f"{prefix}_servo0",
        type="box",
        size=(0.017, 0.023, 0.014),
        pos=(0, 0, 0.012),
        rgba=(0.15, 0.15, 0.15, 1),
        contype=0,
        conaffinity=0,
        mass=0.08,
    )
    ranges = {j.name: (j.low, j.high) for j in info.joints}
    # Per link: its joint, the joint's axis, the offset below the previous axis, and the link's geom (a servo
    # bracket box on the base joint, then capsules that stop short of the next axis so neighbours do not overlap).
    links = (
        ("base", (1, 0, 0), 0.0, _box((0.014, 0.017, LINK1 / 2), (0.2, 0.2, 0.22, 1), 0.09)),
        ("mid", (0, 1, 0), LINK1, _capsule(0.012, LINK2 - 0.012, (0.25, 0.25, 0.3, 1), 0.09)),
        ("tip", (0, 1, 0), LINK2, _capsule(0.009, LINK3 - 0.005, (0.7, 0.7, 0.75, 1), 0.025)),
    )
    body = mount
    for k, (joint, axis, offset, geom) in enumerate(links, start=1):
        body = body.add("body", name=f"{prefix}_link{k}", pos=(0, 0, -offset) if offset else None)
        body.add("joint", name=f"{prefix}_{joint}", type="hinge", axis=axis, range=ranges[f"{prefix}_{joint}"])
        body.add("geom", name=f"{prefix}_l{k}", **geom)
    link3 = body
    link3.add(
        "geom",
        name=f"{prefix}_tip",
        type="sphere",
        size=(TIP_RADIUS,),
        pos=(0, 0, -LINK3),
        rgba=(0.9, 0.4, 0.1, 1),
        mass=0.01,
        friction=(1.0, 0.01, 0.0005),
        condim=3,
    )
    link3.add("site", name=f"{prefix}_tip_site", pos=(0, 0, -LINK3), size=(0.004,), rgba=(1, 1, 0, 1))


def build(spec: Spec) -> RobotParts:
    """The claw's MJCF; its root frame is the plate centre, at the base axes' height, z up."""
    from dm_control import mjcf

    info = ROBOTS["dclaw"]
    root: Any = mjcf.RootElement(model="dclaw")  # Any: MJCF children are made at runtime
    root.default.joint.damping = JOINT_DAMPING
    root.default.joint.armature = ARMATURE
    root.default.joint.frictionloss = FRICTIONLOSS
    root.default.joint.limited = True
    root.default.geom.condim = 3
    root.default.geom.contype = ROBOT_COLLISION_BITS
    root.default.geom.conaffinity = ROBOT_COLLISION_BITS
    root.default.geom.friction = (1.0, 0.01, 0.0005)
    plate = root.worldbody.add("body", name="plate", pos=(0, 0, 0.03))
    plate.add(
        "geom",
        name="plate",
        type="cylinder",
        size=(MOUNT_RADIUS + 0.03, 0.006),
        rgba=(0.3, 0.3, 0.32, 1),
        contype=0,
        conaffinity=0,
    )
    for i in range(3):
        _finger(root.worldbody, i, info)
    return position_servo_hand(
        root,
        spec,
        info.joints,
        (KP, KD, MAX_TORQUE, MAX_VELOCITY),
        np.tile(DEFAULT_POSE, 3),
        profile_velocity=MAX_VELOCITY,
        no_load_speed=DCLAW_SERVO.no_load_speed,
        fingertip_sites=tuple(f"f{i}_tip_site" for i in range(3)),
        attach_pos=(0.0, 0.0, base_height()),
    )


def base_height() -> float:
    """World height of the base joint axes (the robot frame) when attached at ``attach_pos``: a straight finger
    hangs ``MOUNT_CLEARANCE`` above the floor."""
    return FINGER_LENGTH + TIP_RADIUS + MOUNT_CLEARANCE


def inverse_kinematics(azimuth: np.ndarray, radius: np.ndarray, height: np.ndarray) -> np.ndarray:
    """Joint angles that put each finger tip at world polar ``(radius, azimuth)``, ``height`` above the floor.

    Arrays are (N, 3), one column per finger, the polar coordinates centred on the plate's axis; returns (N, 9) in
    catalog joint order. Unreachable points are clamped to the finger's reach (knee-out solution).
    """
    phi = np.array([finger_azimuth(i) for i in range(3)])
    rel = azimuth - phi
    x = radius * np.cos(rel) - MOUNT_RADIUS  # radial, finger frame
    y = radius * np.sin(rel)  # tangential
    z = height - base_height()  # negative: below the base axis
    q0 = np.arctan2(y, -z)
    d = np.sqrt(y**2 + z**2)
    u, v = x, -d + LINK1  # tip relative to the mid axis, in the swung plane
    dist = np.clip(np.sqrt(u**2 + v**2), 1e-6, LINK2 + LINK3 - 1e-6)
    cos_q2 = (dist**2 - LINK2**2 - LINK3**2) / (2 * LINK2 * LINK3)
    q2 = np.arccos(np.clip(cos_q2, -1.0, 1.0))
    psi = np.arctan2(-u, -v)
    q1 = psi - np.arctan2(LINK3 * np.sin(q2), LINK2 + LINK3 * np.cos(q2))
    return np.stack([q0, q1, q2], axis=2).reshape(azimuth.shape[0], 9)
