"""The contract between the model assembler (``model.py``) and a robot module.

A robot module (the paper's shipped generators in ``assets/robots/``, ``robots/mjcf.py`` for an MJCF file),
registered in the catalogue (``schema/catalog.py``, ``register_asset``), exposes one function::

    def build(spec: Spec) -> RobotParts

that builds the robot as its own ``dm_control.mjcf.RootElement`` (the assembler attaches it to the arena at
``attach_pos``/``attach_quat`` and renames its model to ``"robot"``, so every name inside it is prefixed ``robot/``
in the compiled model). Rules the rest of the compiler relies on:

- One actuator per entry of ``joint_names``, in the same order (the order of ``catalog.ROBOTS[type].joints``), each a
  ``<general>`` or ``<position>`` actuator acting on that joint (or, for a commanded Cartesian coordinate such as
  the Sawyer's ``wrist_x``, on the slide joint of that coordinate). The simulated task rewrites the actuators'
  ``gainprm``/``biasprm``/``ctrlrange`` per action mode (PD for position/velocity/acceleration, a pure motor for
  torque/torque_rate), so the MJCF values only need to be the position-mode defaults.
- ``ctrl_range`` is the commanded range per joint (already merged with ``spec.robot.joint_limits``); normalized
  action -1/+1 maps onto its ends in position mode.
- ``kp``/``kd`` are the default PD gains (``spec.robot.gains`` overrides them), ``max_torque`` the force limit of
  each actuator (torque modes map [-1, 1] onto +-max_torque), ``max_velocity`` the joint speed that a normalized
  velocity action of 1 (times ``spec.action.scale``) commands.
- ``profile_velocity`` is the fastest the servo's own set point moves towards a commanded goal (a Dynamixel's
  Profile Velocity), rad/s per joint; ``inf`` where the real controller jumps to the goal. In PD modes the batched
  task ramps the actuator's control at that speed on every physics step, as the servo firmware does.
- ``no_load_speed`` is the motor's top speed, rad/s per joint (``inf``: not modelled): torque modes give the
  actuators the back-EMF damping ``max_torque / no_load_speed`` of a DC motor's torque-speed line.
- Joints with extra passive degrees of freedom that are not commanded (an arm's unused joints) may exist but must
  be held by their own actuators or equality constraints, never left limp; list them nowhere.
- Site names (unprefixed) the term functions look up: ``sites["wrist"]`` (arm robots: the point whose position is
  the ``arm_position`` observation), ``fingertip_sites`` (one site per finger tip, used by scripted controllers and
  renders). Use ``WRIST_SITE`` as the wrist site's name.
- Colliding geoms of the robot use ``contype = conaffinity = ROBOT_COLLISION_BITS`` (see below).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from dexspec.schema import Spec
    from dexspec.schema.catalog import JointInfo

WRIST_SITE = "wrist"
# Collision bits: every geom collides through bit 1 (MuJoCo's default); robot geoms also carry bit 2, so an object
# part that must touch only the robot (the foam spokes, whose flex-vs-floor tests are expensive) uses 2/2.
ROBOT_COLLISION_BITS = 3
ROBOT_ONLY_BITS = 2


@dataclass
class RobotParts:
    """A built robot, ready to be attached to the arena."""

    mjcf_root: Any  # dm_control.mjcf.RootElement; Any: its children (.worldbody, .actuator) are made at runtime
    joint_names: tuple[str, ...]  # commanded joints, order = catalog order = action order
    actuator_names: tuple[str, ...]  # one per joint, same order
    ctrl_range: np.ndarray  # (n, 2) commanded range per joint, radians (metres for slides)
    kp: np.ndarray  # (n,) default position gain, N m / rad (N / m)
    kd: np.ndarray  # (n,) default damping gain of the PD, N m s / rad
    max_torque: np.ndarray  # (n,) actuator force limit, N m (N)
    max_velocity: np.ndarray  # (n,) joint speed of a unit velocity action, rad/s (m/s)
    default_qpos: np.ndarray  # (n,) the pose a reset puts the commanded joints in
    fingertip_sites: tuple[str, ...] = ()
    sites: dict[str, str] = field(default_factory=dict)  # role ("wrist") -> unprefixed site name
    attach_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)  # robot root frame in the world
    attach_quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    max_timestep: float = 0.01  # s: the largest physics step the robot's servos and contacts are stable at
    # (n,) rad/s set point speed limit in PD modes; None (given): inf, no profile. Always an array after __post_init__.
    profile_velocity: np.ndarray = None  # pyright: ignore[reportAssignmentType]
    # (n,) rad/s the motor's top speed (torque modes' back-EMF); None (given): inf. Always an array after __post_init__.
    no_load_speed: np.ndarray = None  # pyright: ignore[reportAssignmentType]

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        if len(self.actuator_names) != n:
            raise ValueError(f"{n} joints but {len(self.actuator_names)} actuators")
        for name in ("kp", "kd", "max_torque", "max_velocity", "default_qpos"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (n,):
                raise ValueError(f"RobotParts.{name} must have shape ({n},), got {value.shape}")
            setattr(self, name, value)
        self.ctrl_range = np.asarray(self.ctrl_range, dtype=float).reshape(n, 2)
        for name in ("profile_velocity", "no_load_speed"):
            value = getattr(self, name)
            setattr(
                self, name, np.broadcast_to(np.asarray(np.inf if value is None else value, dtype=float), (n,)).copy()
            )


def commanded_ranges(spec: Spec, joint_names: tuple[str, ...]) -> np.ndarray:
    """The commanded range per joint of ``joint_names`` (the robot's, in its order): the robot description's
    physical range narrowed by ``spec.robot.joint_limits``, by the one merge rule (``schema.robot_description``);
    a limit that rule refuses raises `RobotDescriptionError` (a ValueError) with its one line."""
    from dexspec.schema.robot_description import describe

    description = describe(spec)
    merged = dict(zip(description.joint_names, description.commanded(spec.robot.joint_limits), strict=True))
    missing = [j for j in joint_names if j not in merged]
    if missing:
        raise ValueError(f"robot {description.name} has no joints {', '.join(missing)}")
    return np.array([merged[j] for j in joint_names], dtype=float).reshape(len(joint_names), 2)


def add_position_servos(
    root: Any,  # mjcf.RootElement
    joint_names: tuple[str, ...],
    ctrl_range: np.ndarray,
    spec: Spec,
    default_kp: float,
    default_kd: float,
    max_torque: float,
) -> tuple[float, float]:
    """One PD position servo per joint (general actuator, affine bias), as Dynamixel and Allegro firmware do.

    Gains come from ``spec.robot.gains`` when set, else the robot's defaults; returns the (kp, kd) used. The
    simulated task rewrites these gains per action mode (``actions.configure_actuators``).
    """
    kp = spec.robot.gains.kp or default_kp
    kd = default_kd if spec.robot.gains.kd is None else spec.robot.gains.kd
    for j, name in enumerate(joint_names):
        add_position_servo(root, name, ctrl_range[j], kp, kd, max_torque)
    return kp, kd


def add_position_servo(
    root: Any,  # mjcf.RootElement
    joint: str,
    ctrl_range: np.ndarray,
    kp: float,
    kd: float,
    max_force: float,
) -> None:
    """One PD position servo named after its ``joint``: force ``kp (ctrl - q) - kd dq``, clipped to ``max_force``.

    The one actuator form the simulated task knows how to rewrite per action mode; hands and arms use it alike.
    """
    root.actuator.add(
        "general",
        name=joint,
        joint=joint,
        ctrllimited=True,
        ctrlrange=ctrl_range,
        forcelimited=True,
        forcerange=(-max_force, max_force),
        gaintype="fixed",
        gainprm=(kp,),
        biastype="affine",
        biasprm=(0, -kp, -kd),
    )


def position_servo_hand(
    root: Any,  # mjcf.RootElement
    spec: Spec,
    joints: tuple[JointInfo, ...],
    servo: tuple[float, float, float, float],
    pose: np.ndarray,
    profile_velocity: float = np.inf,
    no_load_speed: float = np.inf,
    **layout: object,
) -> RobotParts:
    """The `RobotParts` of a hand whose every joint (``joints``, the catalogue's, in order) is one position servo of
    the same model, commanded over the physical range narrowed by ``spec.robot.joint_limits``.

    ``servo`` is (kp, kd, max torque, max velocity) of that model; the spec's gains override kp and kd.
    ``profile_velocity`` is the speed the servo's set point ramps at, ``no_load_speed`` the motor's top speed
    (``inf``: none). ``layout`` passes the hand's own
    fields on (fingertip sites, sites, attachment frame).
    """
    names = tuple(j.name for j in joints)
    ctrl = commanded_ranges(spec, names)
    default_kp, default_kd, max_torque, max_velocity = servo
    kp, kd = add_position_servos(root, names, ctrl, spec, default_kp, default_kd, max_torque)
    n = len(names)
    return RobotParts(
        mjcf_root=root,
        joint_names=names,
        actuator_names=names,
        ctrl_range=ctrl,
        kp=np.full(n, kp),
        kd=np.full(n, kd),
        max_torque=np.full(n, max_torque),
        max_velocity=np.full(n, max_velocity),
        default_qpos=np.clip(pose, ctrl[:, 0], ctrl[:, 1]),
        profile_velocity=np.full(n, profile_velocity),
        no_load_speed=np.full(n, no_load_speed),
        **layout,  # type: ignore[arg-type]
    )
