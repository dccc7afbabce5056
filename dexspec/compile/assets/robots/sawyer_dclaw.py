"""The D'Claw on a reduced Sawyer arm, for the door task.

The paper's action space for the door is the hand's 9 joints plus the horizontal position of the wrist; the arm's
controller keeps the wrist at a fixed height with the hand level. We model exactly that much of the Sawyer: a planar
arm in the robot's x-z plane with a shoulder, an elbow and a wrist pitch joint (real hinges, real link masses, gravity
compensated like the Sawyer's own controller does), carrying the claw with its fingers pointing along +x.

The commanded coordinate ``wrist_x`` is the arm controller's Cartesian set-point axis: a slide joint of a carriage
without geometry that carries nothing (its armature stands for the arm drives' reflected inertia), driven by a
position servo. The arm joints follow it through joint equality
constraints whose polynomials are the arm's analytic inverse kinematics (shoulder = IK(x), elbow = -2 shoulder,
wrist = shoulder for two equal links: the wrist stays at the shoulder's height, the hand level), so the servo's force
moves the arm's links and the arm moves the hand; the hand is never moved by a slide. The IK polynomial is fitted to
the exact ``acos`` over the commanded range (error well under a millimetre, a test checks it).

Frames (robot root = world origin, so ``wrist_x`` is the world x of the wrist site): the shoulder is at
``SHOULDER`` and the wrist site ``WRIST_OFFSET`` in front of the wrist joint, at the shoulder's height.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from dexspec.compile.assets.robots import dclaw
from dexspec.compile.robots.base import WRIST_SITE, RobotParts, add_position_servo, commanded_ranges
from dexspec.schema.catalog import ROBOTS

if TYPE_CHECKING:
    from dexspec.schema import Spec

LINK = 0.40  # m, upper arm and forearm (equal, so the wrist height equals the shoulder height)
SHOULDER = (-0.46, 0.0, 0.30)  # m, shoulder axis in the robot frame; the hand works at this height
WRIST_OFFSET = 0.05  # m, wrist pitch axis -> wrist site (the claw's mounting flange)
CLAW_OFFSET = 0.035  # m, flange -> claw root (the plate sits between)
DEFAULT_X = 0.0  # m, wrist position after a reset
WRIST_KP = 400.0  # N / m, Cartesian stiffness of the arm controller along x
WRIST_KD = 60.0  # N s / m
WRIST_MAX_FORCE = 80.0  # N
WRIST_MAX_SPEED = 0.5  # m/s
ARM_DAMPING = 0.5  # N m s / rad, arm joints
ARM_ARMATURE = 0.02  # kg m^2, reflected rotor inertia of the arm's gearboxes
# kg: reflected inertia of the arm's drives along the set-point axis. A light carriage under the servo's damping
# (kd * dt / m >> 1) chatters between the force limits; with ~1 kg the servo sees the arm's own inertia scale.
CARRIAGE_INERTIA = 1.0
ARM_RGBA = (0.75, 0.1, 0.1, 1.0)  # Sawyer red
IK_DEGREE = 4  # MuJoCo joint equalities take up to quartic polynomials


def shoulder_angle(x: np.ndarray | float) -> np.ndarray:
    """Exact IK: shoulder elevation (rad) that puts the wrist site at robot-frame x, at the shoulder's height."""
    reach = (np.asarray(x, dtype=float) - SHOULDER[0] - WRIST_OFFSET) / (2 * LINK)
    return np.arccos(np.clip(reach, -1.0, 1.0))


def ik_polynomial(x_low: float, x_high: float, x0: float) -> np.ndarray:
    """Coefficients a0..a4 of shoulder - shoulder(x0) = sum a_k (x - x0)^k, least squares over [x_low, x_high]."""
    xs = np.linspace(x_low, x_high, 201)
    coef = np.polynomial.polynomial.polyfit(xs - x0, shoulder_angle(xs) - shoulder_angle(x0), IK_DEGREE)
    return np.asarray(coef, dtype=float)


def _quat_y(angle: float) -> tuple[float, float, float, float]:
    """Rotation about -y by ``angle`` (the arm joints' axis): positive lifts a link pointing along +x."""
    return (math.cos(angle / 2), 0.0, -math.sin(angle / 2), 0.0)


def _hand_spec(spec: Spec) -> Spec:
    """The spec the claw builder sees: ``wrist_x`` is the arm's joint, not the claw's."""
    limits = {k: v for k, v in spec.robot.joint_limits.items() if k != "wrist_x"}
    hand = spec.model_copy(deep=True)
    hand.robot.joint_limits = limits
    return hand


def _arm_hinge(body: Any, name: str, ref: float, limits: tuple[float, float]) -> None:
    """One of the arm's three pitch joints, written at its default-pose angle ``ref``."""
    body.add(
        "joint",
        name=name,
        type="hinge",
        axis=(0, -1, 0),
        ref=ref,
        damping=ARM_DAMPING,
        armature=ARM_ARMATURE,
        range=limits,
        limited=True,
    )


def _arm_link(body: Any, name: str, radius: float, mass: float) -> None:
    """An arm link's capsule along the body's +x, ``LINK`` long: mass and looks, no contacts (like the pedestal)."""
    body.add(
        "geom",
        name=name,
        type="capsule",
        size=(radius,),
        fromto=(0, 0, 0, LINK, 0, 0),
        rgba=ARM_RGBA,
        mass=mass,
        contype=0,
        conaffinity=0,
    )


def build(spec: Spec) -> RobotParts:
    """Arm + claw MJCF; the claw's joints keep their names under the ``hand/`` scope."""
    from dm_control import mjcf

    info = ROBOTS["sawyer_dclaw"]
    claw = dclaw.build(_hand_spec(spec))
    claw.mjcf_root.model = "hand"

    x_range = commanded_ranges(spec, info.joint_names)[-1]
    phys = info.joints[-1]
    x0 = float(np.clip(DEFAULT_X, phys.low, phys.high))
    q0 = float(shoulder_angle(x0))

    root: Any = mjcf.RootElement(model="sawyer_dclaw")  # Any: MJCF children are made at runtime
    root.compiler.angle = "radian"
    dark = (0.2, 0.2, 0.22, 1.0)
    wb = root.worldbody
    wb.add(
        "geom",
        name="pedestal",
        type="cylinder",
        size=(0.07, SHOULDER[2] / 2),
        pos=(SHOULDER[0], 0, SHOULDER[2] / 2),
        rgba=dark,
        contype=0,
        conaffinity=0,
    )
    wb.add("site", name="arm_ref", pos=(0, 0, 0), size=(0.005,), rgba=(0, 0, 0, 0))

    # The set-point carriage of the arm controller: no geometry, carries nothing; its armature stands for the drives.
    carriage = wb.add("body", name="wrist_setpoint", pos=(0, 0, 0))
    carriage.add(
        "joint",
        name="wrist_x",
        type="slide",
        axis=(1, 0, 0),
        range=(phys.low, phys.high),
        limited=True,
        ref=x0,
        armature=CARRIAGE_INERTIA,
        damping=0.0,
    )
    carriage.add("inertial", pos=(0, 0, 0), mass=1e-3, diaginertia=(1e-6, 1e-6, 1e-6))

    # The arm, written in its default pose (joint refs = the IK of DEFAULT_X), links along each body's +x.
    upper = wb.add("body", name="upper_arm", pos=SHOULDER, quat=_quat_y(q0), gravcomp=1.0)
    _arm_hinge(upper, "shoulder", q0, (0.05, 1.5))
    _arm_link(upper, "upper_link", 0.04, 2.0)
    fore = upper.add("body", name="forearm", pos=(LINK, 0, 0), quat=_quat_y(-2 * q0), gravcomp=1.0)
    _arm_hinge(fore, "elbow", -2 * q0, (-3.0, -0.1))
    _arm_link(fore, "fore_link", 0.035, 1.5)
    mount = fore.add("body", name="hand_mount", pos=(LINK, 0, 0), quat=_quat_y(q0), gravcomp=1.0)
    _arm_hinge(mount, "wrist", q0, (0.05, 1.5))
    mount.add(
        "geom",
        name="wrist_link",
        type="cylinder",
        size=(0.035, WRIST_OFFSET / 2),
        pos=(WRIST_OFFSET / 2, 0, 0),
        quat=(0.7071068, 0, 0.7071068, 0),
        rgba=dark,
        mass=0.4,
        contype=0,
        conaffinity=0,
    )
    mount.add("site", name=WRIST_SITE, pos=(WRIST_OFFSET, 0, 0), size=(0.01,), rgba=(0.1, 0.6, 1, 1))
    # The claw hangs along its -z; turn it so its fingers point along +x with finger 0 on top.
    mount.add(
        "site",
        name="claw_mount",
        pos=(WRIST_OFFSET + CLAW_OFFSET, 0, 0),
        quat=(0.7071068, 0, -0.7071068, 0),
        size=(0.005,),
        rgba=(0, 0, 0, 0),
    ).attach(claw.mjcf_root)

    coef = ik_polynomial(phys.low, phys.high, x0)
    solref = (0.01, 1.0)
    root.equality.add("joint", name="ik_shoulder", joint1="shoulder", joint2="wrist_x", polycoef=coef, solref=solref)
    root.equality.add(
        "joint", name="ik_elbow", joint1="elbow", joint2="shoulder", polycoef=(0, -2, 0, 0, 0), solref=solref
    )
    root.equality.add(
        "joint", name="ik_wrist", joint1="wrist", joint2="shoulder", polycoef=(0, 1, 0, 0, 0), solref=solref
    )

    # Actuators: the claw's own (already in its attached model), then the arm's wrist_x servo.
    add_position_servo(root, "wrist_x", x_range, WRIST_KP, WRIST_KD, WRIST_MAX_FORCE)
    hand_names = tuple(f"hand/{n}" for n in claw.joint_names)
    return RobotParts(
        mjcf_root=root,
        joint_names=hand_names + ("wrist_x",),
        actuator_names=tuple(f"hand/{a}" for a in claw.actuator_names) + ("wrist_x",),
        ctrl_range=np.vstack([claw.ctrl_range, x_range[None, :]]),
        kp=np.append(claw.kp, WRIST_KP),
        kd=np.append(claw.kd, WRIST_KD),
        max_torque=np.append(claw.max_torque, WRIST_MAX_FORCE),
        max_velocity=np.append(claw.max_velocity, WRIST_MAX_SPEED),
        default_qpos=np.append(claw.default_qpos, x0),
        profile_velocity=np.append(claw.profile_velocity, np.inf),  # the claw's servos ramp; the arm's set point jumps
        no_load_speed=np.append(claw.no_load_speed, np.inf),
        fingertip_sites=tuple(f"hand/{s}" for s in claw.fingertip_sites),
        sites={"wrist": WRIST_SITE},
        attach_pos=(0.0, 0.0, 0.0),
    )
