"""`dexspec validate` for an MJCF robot: compile its file (no stepping) and check every name the spec uses.

The spec language cannot import MuJoCo, so `dexspec validate` passes this (with the object's check) as the loader's
``model_check``. One `Issue` per problem, at the spec field that named the thing, saying which file was read and
which names of the right kind it has: each of ``robot.joints`` must be a hinge or a slide with a range (the file's,
or ``robot.ranges``), each fingertip site must exist, and the file must bring no actuators of its own (the servo
profile adds one PD position servo per joint, the one actuator form every action mode rewrites).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from dexspec.compile.objects.mjcf_check import _listed, _names, compile_file, joint_kinds
from dexspec.schema.robot_description import FILE_ACTUATORS, STATE_KINDS, RobotDescriptionError, describe
from dexspec.schema.semantic import Issue

if TYPE_CHECKING:
    import mujoco

    from dexspec.schema.models import Spec

RANGE_TOLERANCE = 1e-6  # rad: MuJoCo stores ranges as float64 from the same text; anything more is a reader bug


def check(spec: Spec) -> list[Issue]:
    """Every problem of the spec's MJCF robot against its compiled file (empty for built-in robots)."""
    robot = spec.robot
    if robot.type != "mjcf":
        return []
    file = Path(robot.file)  # type: ignore[union-attr]
    model, problems = compile_file(file)
    if model is None:
        return [Issue(("robot", "file"), p) for p in problems]
    issues = list(_joints(spec, model, file.name))
    sites = _names(model, "site", model.nsite)
    for i, name in enumerate(robot.fingertip_sites):  # type: ignore[union-attr]
        if name not in sites:
            issues.append(
                Issue(
                    ("robot", "fingertip_sites", i), f"no site '{name}' in {file.name} (sites there: {_listed(sites)})"
                )
            )
    if robot.servo == FILE_ACTUATORS:  # type: ignore[union-attr]
        issues.extend(_file_actuators(spec, model, file.name))
    elif model.nu:
        issues.append(
            Issue(
                ("robot", "file"),
                f"{file.name} has {model.nu} actuators; the servo profile '{robot.servo}' adds one position servo "  # type: ignore[union-attr]
                "per joint of robot.joints: remove the file's <actuator> section",
            )
        )
    if not issues:
        issues.extend(_ranges(spec, model, file.name))
    return issues


def _joints(spec: Spec, model: mujoco.MjModel, shown: str):
    kinds = joint_kinds(model)
    state = [f"{n} ({k})" for n, k in kinds.items() if k in STATE_KINDS and n]
    for i, name in enumerate(spec.robot.joints):  # type: ignore[union-attr]
        loc = ("robot", "joints", i)
        if name not in kinds:
            yield Issue(loc, f"no joint '{name}' in {shown} (hinge and slide joints there: {_listed(state)})")
        elif kinds[name] not in STATE_KINDS:  # a servo commands a hinge or a slide, never a free joint
            yield Issue(
                loc,
                f"joint '{name}' in {shown} is a {kinds[name]} joint; a commanded joint must be a hinge or a slide "
                f"(there: {_listed(state)})",
            )


def file_servos(model: mujoco.MjModel, joints: list[str]) -> tuple[dict[str, tuple[float, float, float]], list[str]]:
    """joint -> (kp, kd, force limit) of the file's PD position actuator on each joint, and the problems found.

    The one actuator form every action mode can rewrite: a fixed gain ``kp`` and an affine bias ``-kp q - kd dq``
    (``<position kp= kv=>`` or the equivalent ``<general>``), force-limited, one per commanded joint and no other."""
    servos: dict[str, tuple[float, float, float]] = {}
    problems: list[str] = []
    seen: set[str] = set()  # joints with an actuator, usable or not
    for i in range(model.nu):
        name = model.actuator(i).name or f"#{i}"
        jid = int(model.actuator_trnid[i, 0])
        joint = model.joint(jid).name if int(model.actuator_trntype[i]) == 0 and jid >= 0 else None
        if joint not in joints:
            problems.append(f"actuator '{name}' does not drive one of robot.joints")
            continue
        seen.add(joint)
        kp, bias = float(model.actuator_gainprm[i, 0]), model.actuator_biasprm[i]
        pd = int(model.actuator_gaintype[i]) == 0 and int(model.actuator_biastype[i]) == 1
        if not pd or kp <= 0 or abs(float(bias[0])) > 0 or abs(float(bias[1]) + kp) > 1e-9 * kp:
            problems.append(f"actuator '{name}' is not a PD position servo (<position kp=... kv=...>)")
        elif not model.actuator_forcelimited[i]:
            problems.append(f"actuator '{name}' has no forcerange: the servo's torque limit")
        elif joint in servos:
            problems.append(f"joint '{joint}' has two actuators")
        else:
            servos[joint] = (kp, -float(bias[2]), float(model.actuator_forcerange[i, 1]))
    problems.extend(f"joint '{j}' has no actuator" for j in joints if j not in seen)
    return servos, problems


def _file_actuators(spec: Spec, model: mujoco.MjModel, shown: str):
    for problem in file_servos(model, list(spec.robot.joints))[1]:  # type: ignore[union-attr]
        yield Issue(("robot", "servo"), f"servo: file, but in {shown} {problem}")


def _ranges(spec: Spec, model: mujoco.MjModel, shown: str):
    """Each joint's range as the robot description reads it, against MuJoCo's compiled one."""
    try:
        description = describe(spec)
    except RobotDescriptionError as err:
        field, _, message = str(err).partition(": ")
        yield Issue(tuple(field.split(".")), message)
        return
    given = spec.robot.ranges  # type: ignore[union-attr]
    for i, joint in enumerate(description.joints):
        if joint.name in given:
            continue
        jid = model.joint(joint.name).id
        low, high = (float(v) for v in model.jnt_range[jid])
        if (
            not model.jnt_limited[jid]
            or abs(low - joint.low) > RANGE_TOLERANCE
            or abs(high - joint.high) > RANGE_TOLERANCE
        ):
            yield Issue(
                ("robot", "joints", i),
                f"joint '{joint.name}' in {shown}: MuJoCo compiles its range to [{low:.4g}, {high:.4g}] "
                f"(limited: {bool(model.jnt_limited[jid])}) but dexspec reads [{joint.low:.4g}, {joint.high:.4g}]; "
                "write range= on the joint itself or give robot.ranges",
            )
