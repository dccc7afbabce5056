"""One backend-neutral description of a spec's robot: joints, physical ranges, the joint-limit merge, servo profile,
start pose. Simulation (``compile/robots``), hardware (``hardware/driver/safety.py``, the hardware task, the emulator)
and validation (``schema/semantic.py``) all read it, so the three cannot disagree on what a joint may do.

The merge rule, written once (`RobotDescription.commanded`): ``robot.joint_limits`` may only narrow a joint's
physical range; a limit outside it is an error (one line naming the joint and both ranges), an unknown joint name
too. The commanded range is then the spec's limit (the intersection, since it lies inside).

A built-in robot is described by the catalogue (``catalog.ROBOTS``); an ``robot: {type: mjcf, ...}`` robot by its
file, read here with the standard library only (this package imports no simulator): joint kinds and ranges,
following ``<default>`` classes, ``childclass`` and ``<include>``. ``dexspec validate`` also compiles the file with
MuJoCo (``compile/robots/mjcf_check.py``), which reports a joint that is missing or of the wrong kind.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from dexspec.schema.catalog import ROBOTS, SERVO_PROFILES, JointInfo, ServoProfile

if TYPE_CHECKING:
    from dexspec.schema.bodies import MjcfRobot
    from dexspec.schema.models import Spec

FILE_ACTUATORS = "file"  # robot.servo: the file's own PD position actuators, one per joint (simulation only)
LIMIT_TOLERANCE = 1e-9  # rad: a limit written in degrees may round a hair past the physical range
STATE_KINDS = ("hinge", "slide")


class RobotDescriptionError(ValueError):
    """The robot cannot be described: its file or a joint is unusable, or a joint limit is wrong (one line)."""


@dataclass(frozen=True)
class RobotDescription:
    """What every backend knows about the robot before any model is built."""

    name: str  # the catalogue name, or the MJCF file's name
    joints: tuple[JointInfo, ...]  # commanded joints in action order, with their physical ranges
    servo: ServoProfile | None  # every joint's servo (None: the robot's builder has its own actuators)
    default_pose: tuple[float, ...]  # () where the builder decides (robots without hardware)
    hardware_available: bool  # whether a Dynamixel bus can drive it (one servo of ``servo`` per joint)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def limit_problems(self, joint_limits: dict) -> list[tuple[str, str, bool]]:
        """(joint, message, at_key) for each entry of ``robot.joint_limits`` the merge rule refuses."""
        from dexspec.schema.errors import suggest

        joints = {j.name: j for j in self.joints}
        out = []
        for name, rng in joint_limits.items():
            if name not in joints:
                known = ", ".join(joints)
                out.append(
                    (
                        name,
                        f"unknown joint '{name}' of robot {self.name}{suggest(name, joints)} (joints: {known})",
                        True,
                    )
                )
                continue
            j = joints[name]
            if rng.low < j.low - LIMIT_TOLERANCE or rng.high > j.high + LIMIT_TOLERANCE:
                out.append(
                    (
                        name,
                        f"[{rng.low:.4g}, {rng.high:.4g}] rad ({_deg(rng.low)}..{_deg(rng.high)}) is outside the "
                        f"physical range of {self.name} joint {name}, [{j.low:.4g}, {j.high:.4g}] rad "
                        f"({_deg(j.low)}..{_deg(j.high)})",
                        False,
                    )
                )
        return out

    def commanded(self, joint_limits: dict) -> list[tuple[float, float]]:
        """The commanded range per joint: the physical one, narrowed by ``joint_limits`` (the one merge rule)."""
        problems = self.limit_problems(joint_limits)
        if problems:
            name, message, _ = problems[0]
            raise RobotDescriptionError(f"robot.joint_limits.{name}: {message}")
        ranges = [(j.low, j.high) for j in self.joints]
        for name, rng in joint_limits.items():
            i = self.joint_names.index(name)
            ranges[i] = (max(rng.low, ranges[i][0]), min(rng.high, ranges[i][1]))
        return ranges

    def start_pose(self, commanded: list[tuple[float, float]]) -> tuple[float, ...]:
        """The pose a reset puts the joints in: the default pose (each range's middle without one), clamped."""
        pose = self.default_pose or tuple(0.5 * (lo + hi) for lo, hi in commanded)
        return tuple(min(max(q, lo), hi) for q, (lo, hi) in zip(pose, commanded, strict=True))


def _deg(radians: float) -> str:
    return f"{math.degrees(radians):.3g}deg"


def joint_names(spec: Spec) -> tuple[str, ...]:
    """The robot's commanded joints in action order (no file read: an MJCF robot's spec lists them)."""
    robot = spec.robot
    if robot.type == "mjcf":
        return tuple(robot.joints)  # type: ignore[union-attr]
    return ROBOTS[robot.type].joint_names


def robot_file(spec: Spec, spec_dir: Path | None = None) -> Path:
    """An MJCF robot's file: relative to ``spec_dir`` (a loaded spec's is already absolute)."""
    path = Path(spec.robot.file)  # type: ignore[union-attr]
    return (path if path.is_absolute() or spec_dir is None else spec_dir / path).resolve()


def describe(spec: Spec, spec_dir: Path | None = None) -> RobotDescription:
    """The spec's robot (an MJCF robot's file read; raises `RobotDescriptionError` with one line if it cannot)."""
    robot = spec.robot
    if robot.type != "mjcf":
        info = ROBOTS[robot.type]
        return RobotDescription(info.name, info.joints, info.servo, info.default_pose, info.hardware_available)
    return _describe_mjcf(robot, robot_file(spec, spec_dir))  # type: ignore[arg-type]


def _describe_mjcf(robot: MjcfRobot, file: Path) -> RobotDescription:
    if robot.servo not in SERVO_PROFILES and robot.servo != FILE_ACTUATORS:
        raise RobotDescriptionError(f"robot.servo: unknown servo profile '{robot.servo}' ({', '.join(SERVO_PROFILES)})")
    try:
        stat = file.stat()
    except OSError as err:
        raise RobotDescriptionError(f"robot.file: {file.name} cannot be read: {err.strerror}") from err
    found = read_joints(str(file), stat.st_mtime_ns, stat.st_size)
    joints = []
    for name in robot.joints:
        if name not in found:
            raise RobotDescriptionError(f"robot.joints: no joint '{name}' in {file.name}")
        kind, rng = found[name]
        if kind not in STATE_KINDS:
            raise RobotDescriptionError(f"robot.joints: joint '{name}' in {file.name} is a {kind} joint")
        if name in robot.ranges:
            rng = (robot.ranges[name].low, robot.ranges[name].high)
        if rng is None:
            raise RobotDescriptionError(
                f"robot.joints: joint '{name}' in {file.name} has no range; give it one there or in robot.ranges"
            )
        joints.append(JointInfo(name, *rng))
    if robot.default_pose is not None and len(robot.default_pose) != len(joints):
        raise RobotDescriptionError(
            f"robot.default_pose: {len(robot.default_pose)} angles for {len(joints)} joints; expected one per joint"
        )
    pose = tuple(robot.default_pose) if robot.default_pose is not None else ()
    if robot.servo == FILE_ACTUATORS:  # the file's actuators: no Dynamixel profile, so no hardware backend
        return RobotDescription(file.name, tuple(joints), None, pose, False)
    base = SERVO_PROFILES[robot.servo]
    over = robot.servo_overrides
    servo = ServoProfile(
        kp=base.kp,
        kd=base.kd,
        max_torque=over.max_torque or base.max_torque,
        max_velocity=over.max_velocity or base.max_velocity,
        no_load_speed=over.no_load_speed or base.no_load_speed,
    )
    return RobotDescription(file.name, tuple(joints), servo, pose, True)


@lru_cache(maxsize=32)
def read_joints(file: str, mtime_ns: int, size: int) -> dict[str, tuple[str, tuple[float, float] | None]]:
    """Joint name -> (kind, range or None when unlimited) of an MJCF file, by MuJoCo's default-class rules
    (``mtime_ns``/``size``: the cache key, so an edited file is read again)."""
    try:
        root = ET.parse(file).getroot()
    except (ET.ParseError, OSError) as err:
        raise RobotDescriptionError(f"robot.file: {Path(file).name} is not a readable MJCF file: {err}") from err
    _inline_includes(root, Path(file).parent, 0)
    defaults: dict[str, tuple[str | None, dict[str, str]]] = {}  # class -> (parent class, joint attributes)

    def walk_defaults(element: ET.Element, parent: str | None) -> None:
        name = element.get("class", "main") if parent is not None else "main"
        joint = element.find("joint")
        defaults[name] = (parent, dict(joint.attrib) if joint is not None else {})
        for child in element.findall("default"):
            walk_defaults(child, name)

    for top in root.findall("default"):
        walk_defaults(top, None)

    def attr(cls: str, key: str, own: dict[str, str]) -> str | None:
        if key in own:
            return own[key]
        at: str | None = cls
        while at is not None and at in defaults:
            parent, values = defaults[at]
            if key in values:
                return values[key]
            at = parent
        return None

    out: dict[str, tuple[str, tuple[float, float] | None]] = {}

    def walk_bodies(element: ET.Element, childclass: str) -> None:
        for child in element:
            if child.tag == "body":
                walk_bodies(child, child.get("childclass", childclass))
            elif child.tag == "freejoint":
                out[child.get("name", "")] = ("free", None)
            elif child.tag == "joint":
                own = dict(child.attrib)
                cls = own.get("class", childclass)
                kind = attr(cls, "type", own) or "hinge"
                text, limited = attr(cls, "range", own), attr(cls, "limited", own)
                rng = None
                if text is not None and limited != "false":
                    low, high = (float(v) for v in text.split())
                    rng = (low, high)
                out[own.get("name", "")] = (kind, rng)

    for world in root.findall("worldbody"):
        walk_bodies(world, "main")
    return out


def _inline_includes(element: ET.Element, folder: Path, depth: int) -> None:
    """Replace each ``<include file=...>`` by the children of the included file: only files in the robot's folder,
    at most 16 deep (a loop ends there; ``mjcf_file.scan`` names it when validate compiles the file)."""
    if depth > 16:
        raise RobotDescriptionError("robot.file: includes nested deeper than 16 files")
    children: list[ET.Element] = []
    for child in list(element):
        if child.tag != "include":
            _inline_includes(child, folder, depth)
            children.append(child)
            continue
        target = (folder / child.get("file", "")).resolve()
        try:
            target.relative_to(folder.resolve())
        except ValueError:
            raise RobotDescriptionError(
                f"robot.file: include {child.get('file')} lies outside the robot's folder"
            ) from None
        try:
            included = ET.parse(target).getroot()
        except (ET.ParseError, OSError) as err:
            raise RobotDescriptionError(f"robot.file: include {child.get('file')} cannot be read: {err}") from err
        _inline_includes(included, folder, depth + 1)
        children.extend(list(included))
    element[:] = children
