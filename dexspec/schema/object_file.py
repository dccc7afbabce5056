"""The checks of an ``object: {type: mjcf, file: ...}`` section that need no simulator: the file and the goal's kind.

The file must lie inside the spec's folder (a spec from elsewhere must not read ``/etc/...`` or ``../../secret``
into a run folder) and exist; a position goal needs a slide joint, which only an MJCF object can have. Whether the
named joint, sites and bodies exist in the file, and what kind each joint is, is checked by compiling the file
(``dexspec.compile.objects.mjcf_check``), which `dexspec validate` runs after these.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from dexspec.schema.bodies import MjcfObject
from dexspec.schema.provenance import display_name

if TYPE_CHECKING:
    from dexspec.schema.models import Spec
    from dexspec.schema.semantic import Issue

MJCF_SUFFIXES = (".xml", ".mjcf")
# What a term reads of the state joint, by the observations it needs (``core/terms/declare.py``'s OBJECT_STATE and
# OBJECT_POSE; ``tests/schema/test_free_object.py`` keeps the copies equal): a hinge's or slide's position, or a
# free joint's orientation.
ANGLE_OBSERVATIONS = ("object_angle", "goal_distance", "object_angle_sincos")
POSE_OBSERVATIONS = ("object_pose", "object_orientation_error")


def state_reads(spec: Spec) -> Iterator[tuple[tuple, str, str]]:
    """(field, term, "angle" | "pose") of every term of the spec that reads the state joint, and what it reads:
    a free joint has no angle, a hinge or slide no orientation, and `dexspec validate` says so per term."""
    from dexspec.schema import catalog

    def reads(needs: tuple[str, ...]) -> str | None:
        if needs and set(needs) <= set(POSE_OBSERVATIONS):
            return "pose"
        if needs and set(needs) <= set(ANGLE_OBSERVATIONS):
            return "angle"
        return None

    for i, name in enumerate(spec.observation.names):
        what = "pose" if name in POSE_OBSERVATIONS else "angle" if name in (*ANGLE_OBSERVATIONS, "goal") else None
        if what:
            yield ("observation", "terms", i), name, what
    for key, term in spec.reward.items():
        what = reads(catalog.REWARD_TERMS[term.term].needs_any)
        if what:
            yield ("reward", key, "term"), term.term, what
    what = reads(catalog.SUCCESS_SIGNALS[spec.success.signal].needs_any)
    if what:
        yield ("success", "signal"), spec.success.signal, what


def resolve(spec_dir: Path, file: str) -> Path:
    """The object file's absolute path: relative to the spec's folder unless absolute."""
    path = Path(file)
    return (path if path.is_absolute() else spec_dir / path).resolve()


def inside(path: Path, folder: Path) -> bool:
    """Whether ``path`` (resolved: symlinks and ``..`` followed) lies in ``folder``."""
    try:
        path.resolve().relative_to(folder.resolve())
    except ValueError:
        return False
    return True


def check(spec: Spec, spec_dir: Path) -> Iterator[Issue]:
    from dexspec.schema.semantic import Issue

    obj = spec.object
    if not isinstance(obj, MjcfObject):
        for loc, term, what in state_reads(spec):
            if what == "pose":
                yield Issue(loc, f"{term} reads a free joint's orientation; object '{obj.type}' turns on a hinge")
        if spec.goal.is_orientation:
            field = "orientation" if spec.goal.orientation is not None else "euler"
            yield Issue(
                ("goal", field), f"a goal orientation needs a free state joint; object '{obj.type}' turns on a hinge"
            )
        if spec.goal.is_position:
            field = "position" if spec.goal.position is not None else "position_range"
            yield Issue(
                ("goal", field),
                f"a position goal (metres) needs a slide state joint; object '{obj.type}' turns on a hinge: "
                "give goal.angle or goal.range",
            )
        return
    file = resolve(spec_dir, obj.file)
    if not inside(file, spec_dir):
        yield Issue(("object", "file"), f"{obj.file} lies outside the spec's folder {display_name(spec_dir)}")
        return
    if file.suffix.lower() not in MJCF_SUFFIXES:
        yield Issue(("object", "file"), f"{obj.file}: expected an MJCF file ({', '.join(MJCF_SUFFIXES)})")
    elif not file.is_file():
        yield Issue(("object", "file"), f"{display_name(file)} does not exist (relative to the spec file's folder)")
    if obj.euler is not None and obj.quat is not None:
        yield Issue(("object", "quat"), "give the mount orientation once: euler or quat, not both")
    yield from _sensors(spec, obj)


def _sensors(spec: Spec, obj: MjcfObject) -> Iterator[Issue]:
    """On hardware the state joint needs its sensor (``object.sensors``), a servo that is no finger's; what kind
    of joint it measures (a free joint: nothing can) is checked against the compiled file (``mjcf_check``)."""
    from dexspec.schema.semantic import Issue

    for name in obj.sensors:
        if name != obj.joint:
            yield Issue(
                ("object", "sensors", name), f"'{name}' is not the state joint '{obj.joint}': only it is measured"
            )
    sensor = obj.sensors.get(obj.joint)
    if spec.backend != "hardware":
        return
    if sensor is None:
        yield Issue(
            ("object", "sensors"),
            f"on hardware nothing measures the state joint '{obj.joint}': declare its servo, "
            f"object.sensors: {{{obj.joint}: {{dynamixel_id: N}}}} (a hinge or a slide; nothing measures a free pose)",
        )
    elif spec.hardware is not None and sensor.dynamixel_id in spec.hardware.motor_ids:
        yield Issue(
            ("object", "sensors", obj.joint, "dynamixel_id"),
            f"id {sensor.dynamixel_id} of joint '{obj.joint}''s sensor is also a finger motor id (hardware.motor_ids)",
        )


def sensor_id(spec: Spec) -> int | None:
    """The Dynamixel id that measures the object's state: an MJCF object's declared sensor, else (the paper's
    objects) ``hardware.object_motor_id``; None without a hardware section."""
    obj = spec.object
    if isinstance(obj, MjcfObject) and obj.joint in obj.sensors:
        return obj.sensors[obj.joint].dynamixel_id
    return None if spec.hardware is None else spec.hardware.object_motor_id
