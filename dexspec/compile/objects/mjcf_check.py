"""`dexspec validate` for an MJCF object: compile the file (no stepping) and check every name the spec uses.

The spec language cannot import MuJoCo, so `dexspec.schema.loader.check_spec` takes this as its ``model_check``.
Each problem is an `Issue` at the spec field that named the thing (its file line comes from the loader), saying
which MJCF file was read and which names of the right kind it does have: the state joint (a hinge or a slide, and
the goal and start range in its unit), the object's sites, and the joint, site and body params of reward terms.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from dexspec.compile.objects.mjcf_file import scan
from dexspec.schema.bodies import MjcfObject
from dexspec.schema.catalog import REWARD_TERMS
from dexspec.schema.object_file import state_reads
from dexspec.schema.semantic import Issue

if TYPE_CHECKING:
    import mujoco

    from dexspec.schema.models import Spec

STATE_KINDS = {0: "free", 2: "slide", 3: "hinge"}  # mjtJoint values a state joint may have
KIND_NAMES = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}


def compile_file(file: Path) -> tuple[mujoco.MjModel | None, list[str]]:
    """The compiled object model, or None and the one-line problems (scan first: nothing hostile is compiled)."""
    found = scan(file)
    if found.problems:
        return None, found.problems
    import mujoco

    try:
        return mujoco.MjModel.from_xml_path(str(file)), []
    except ValueError as err:  # MuJoCo's XML/compile error: the first line names the element
        first = str(err).strip().splitlines()
        return None, [f"{file.name}: MuJoCo cannot compile it: {' '.join(first[:2])}"]


def _names(model: mujoco.MjModel, kind: str, count: int) -> list[str]:
    return [getattr(model, kind)(i).name for i in range(count) if getattr(model, kind)(i).name]


def _listed(names: list[str]) -> str:
    return ", ".join(names) if names else "none"


def check(spec: Spec) -> list[Issue]:
    """Every problem of the spec's MJCF object against its compiled file (empty for built-in objects)."""
    obj = spec.object
    if not isinstance(obj, MjcfObject):
        return []
    file = Path(obj.file)
    model, problems = compile_file(file)
    if model is None:
        return [Issue(("object", "file"), p) for p in problems]
    return list(_joint(spec, obj, model, file.name)) + list(_elements(spec, obj, model, file.name))


def joint_kinds(model: mujoco.MjModel) -> dict[str, str]:
    return {model.joint(i).name: KIND_NAMES.get(int(model.jnt_type[i]), "?") for i in range(model.njnt)}


def _joint(spec: Spec, obj: MjcfObject, model: mujoco.MjModel, shown: str):
    kinds = joint_kinds(model)
    state = [f"{n} ({k})" for n, k in kinds.items() if k in STATE_KINDS.values() and n]
    if obj.joint not in kinds:
        yield Issue(
            ("object", "joint"),
            f"no joint '{obj.joint}' in {shown} (hinge, slide and free joints there: {_listed(state)})",
        )
        return
    kind = kinds[obj.joint]
    if kind not in STATE_KINDS.values():
        yield Issue(
            ("object", "joint"),
            f"joint '{obj.joint}' in {shown} is a {kind} joint; the state joint must be a hinge, a slide or free "
            f"(there: {_listed(state)})",
        )
        return
    yield from _reads(spec, obj, model, shown, kind)
    yield from _sensor(spec, obj, shown, kind)
    if kind == "free":
        return
    goal = spec.goal
    if goal.is_orientation:
        field = "orientation" if goal.orientation is not None else "euler"
        yield Issue(
            ("goal", field), f"joint '{obj.joint}' in {shown} is a {kind}: a goal orientation needs a free joint"
        )
        return
    if kind == "hinge" and goal.is_position:
        field = "position" if goal.position is not None else "position_range"
        yield Issue(
            ("goal", field), f"joint '{obj.joint}' in {shown} is a hinge: its goal is an angle (goal.angle, goal.range)"
        )
    if kind == "slide" and not goal.is_position:
        field = "range" if goal.range is not None else "angle"
        yield Issue(
            ("goal", field),
            f"joint '{obj.joint}' in {shown} is a slide: its goal is a position in metres "
            "(goal.position or goal.position_range, e.g. 3cm)",
        )
    if kind == "hinge" and obj.initial_position is not None:
        yield Issue(("object", "initial_position"), f"joint '{obj.joint}' in {shown} is a hinge: use initial_angle")
    if kind == "slide" and (obj.initial_angle.low, obj.initial_angle.high) != (0.0, 0.0):  # a resolved spec: [0, 0]
        yield Issue(("object", "initial_angle"), f"joint '{obj.joint}' in {shown} is a slide: use initial_position")


def _sensor(spec: Spec, obj: MjcfObject, shown: str, kind: str):
    """What a declared sensor can measure: a hinge's angle, a slide's position through ``metres_per_rad``; no
    Dynamixel measures a free object's pose, and dexspec has no other sensor source."""
    sensor = obj.sensors.get(obj.joint)
    if spec.backend == "hardware" and kind == "free":
        yield Issue(
            ("object", "joint"),
            f"joint '{obj.joint}' in {shown} is a free joint: on hardware nothing measures a free object's pose "
            "(a Dynamixel reads a hinge or a slide; no other sensor source exists yet)",
        )
    elif sensor is not None and kind == "slide" and sensor.metres_per_rad is None:
        yield Issue(
            ("object", "sensors", obj.joint),
            f"joint '{obj.joint}' in {shown} is a slide: its servo reads it through metres_per_rad (e.g. 1cm)",
        )
    elif sensor is not None and kind == "hinge" and sensor.metres_per_rad is not None:
        yield Issue(
            ("object", "sensors", obj.joint, "metres_per_rad"),
            f"joint '{obj.joint}' in {shown} is a hinge: its servo reads radians (leave metres_per_rad out)",
        )


def _reads(spec: Spec, obj: MjcfObject, model: mujoco.MjModel, shown: str, kind: str):
    """A free joint has no angle and a hinge or slide no orientation: each term that asks is refused, naming both;
    a free joint's goal is an orientation, and its body must be the file's only top-level element."""
    for loc, term, what in state_reads(spec):
        if kind == "free" and what == "angle":
            yield Issue(
                loc,
                f"{term} reads the angle of a hinge or slide; joint '{obj.joint}' in {shown} is a free joint "
                "(its terms: object_pose, object_orientation_error, object_orientation_within)",
            )
        elif kind != "free" and what == "pose":
            yield Issue(
                loc, f"{term} reads a free joint's orientation; joint '{obj.joint}' in {shown} is a {kind} joint"
            )
    if kind != "free":
        return
    goal = spec.goal
    for field in ("angle", "range", "position", "position_range"):
        if field in goal.model_fields_set and getattr(goal, field) is not None:
            yield Issue(
                ("goal", field),
                f"joint '{obj.joint}' in {shown} is a free joint: its goal is an orientation (goal.orientation "
                "[w, x, y, z] or goal.euler [0, 0, 90deg])",
            )
    if not goal.is_orientation and not {"angle", "range", "position", "position_range"} & goal.model_fields_set:
        yield Issue(("goal",), f"joint '{obj.joint}' in {shown} is a free joint: give goal.orientation or goal.euler")
    if obj.initial_position is not None:
        yield Issue(
            ("object", "initial_position"),
            f"joint '{obj.joint}' in {shown} is a free joint: initial_angle turns its start about the vertical",
        )
    body = int(model.jnt_bodyid[model.joint(obj.joint).id])
    top = [model.body(b).name for b in range(1, model.nbody) if int(model.body_parentid[b]) == 0]
    loose = int(model.body_geomnum[0]) + sum(1 for i in range(model.nsite) if int(model.site_bodyid[i]) == 0)
    if int(model.body_parentid[body]) != 0 or len(top) != 1 or loose:
        yield Issue(
            ("object", "joint"),
            f"free joint '{obj.joint}' in {shown}: its body must be the worldbody's only element (top-level "
            f"bodies there: {_listed(top)}; geoms and sites on the worldbody: {loose})",
        )


def _elements(spec: Spec, obj: MjcfObject, model: mujoco.MjModel, shown: str):
    sites = _names(model, "site", model.nsite)
    bodies = _names(model, "body", model.nbody)
    for i, name in enumerate(obj.sites):
        if name not in sites:
            yield Issue(("object", "sites", i), f"no site '{name}' in {shown} (sites there: {_listed(sites)})")
    kinds = joint_kinds(model)
    for key, term in spec.reward.items():
        for param, kind in REWARD_TERMS[term.term].params.items():
            value = str(term.params.get(param, ""))
            loc = ("reward", key, "params", param)
            if kind == "site" and value not in sites:
                yield Issue(loc, f"no site '{value}' in {shown} (sites there: {_listed(sites)})")
            elif kind == "body" and value not in bodies[1:]:
                yield Issue(loc, f"no body '{value}' in {shown} (bodies there: {_listed(bodies[1:])})")
            elif kind == "joint" and value != obj.joint and kinds.get(obj.joint) in STATE_KINDS.values():
                there = f"a {kinds[value]} joint" if value in kinds else "not a joint"
                yield Issue(
                    loc,
                    f"'{value}' in {shown} is {there}; {term.term} reads the state joint, object.joint "
                    f"'{obj.joint}' ({kinds.get(obj.joint, '?')})",
                )
