"""An object from the user's MJCF file (``object: {type: mjcf, file: ..., joint: ...}``).

The file's worldbody becomes the object (dm_control reads its meshes and textures from the file's folder); the
assembler mounts it at the spec's ``pos`` and ``euler``/``quat``. The spec's ``joint`` is the state joint: its qpos
is the object state every term reads (``BatchState.object_angle``: radians for a hinge, metres for a slide), and
the start range of the spec is written to it at reset. A free state joint's pose is the state of the pose terms
(``BatchState.object_pose``); its start is the file's pose turned about the vertical by the drawn start angle.
Site roles are the site names; each body a ``body_height``
term reads gets an invisible site at its origin (role ``body:NAME``), so the site kinematics every engine already
computes give the body's position. The file is scanned and compiled first (``mjcf_check``): a broken or hostile
file stops here with its one-line problem, never inside dm_control.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dexspec.compile.objects.base import ObjectParts
from dexspec.schema.bodies import MjcfObject
from dexspec.schema.catalog import REWARD_TERMS

if TYPE_CHECKING:
    from dexspec.schema import Spec

BODY_SITE = "dexspec_body_{}"  # the site added at a body whose height a term reads
DEFAULT_SLIDE_SPAN = 0.2  # m: the noise scale of an unlimited slide (a limited joint uses its range)


def body_role(body: str) -> str:
    return f"body:{body}"


def mount_quat(obj: MjcfObject) -> tuple[float, float, float, float]:
    """The mount orientation (w, x, y, z): ``quat`` as given, ``euler`` as MuJoCo's default xyz sequence."""
    if obj.quat is not None:
        w, x, y, z = obj.quat
        n = math.sqrt(w * w + x * x + y * y + z * z) or 1.0
        return (w / n, x / n, y / n, z / n)
    if obj.euler is None:
        return (1.0, 0.0, 0.0, 0.0)
    import mujoco
    import numpy as np

    quat = np.zeros(4)
    mujoco.mju_euler2Quat(quat, np.asarray(obj.euler, dtype=float), "xyz")
    return (float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3]))


def build(spec: Spec) -> ObjectParts:
    from dm_control import mjcf

    from dexspec.compile.model import ModelBuildError
    from dexspec.compile.objects.mjcf_check import check, compile_file, joint_kinds

    obj = spec.object
    assert isinstance(obj, MjcfObject), "model.build picks this builder for object.type 'mjcf' only"
    problems = check(spec)
    if problems:
        raise ModelBuildError("; ".join(f"object.{'.'.join(map(str, p.loc[1:]))}: {p.message}" for p in problems))
    model, _ = compile_file(Path(obj.file))
    assert model is not None  # check() compiled it
    root: Any = mjcf.from_path(obj.file)
    sites = {name: name for name in obj.sites}
    for term in spec.reward.values():
        for param, kind in REWARD_TERMS[term.term].params.items():
            name = str(term.params[param])
            if kind == "site":
                sites[name] = name
            elif kind == "body" and body_role(name) not in sites:
                site = BODY_SITE.format(name)
                root.find("body", name).add("site", name=site, size=(0.001,), rgba=(0, 0, 0, 0), group=5)
                sites[body_role(name)] = site
    jid = model.joint(obj.joint).id
    if joint_kinds(model)[obj.joint] == "free":
        return _free(root, obj, model, sites)
    if model.jnt_limited[jid]:
        low, high = (float(v) for v in model.jnt_range[jid])
    elif joint_kinds(model)[obj.joint] == "slide":
        low, high = -DEFAULT_SLIDE_SPAN / 2, DEFAULT_SLIDE_SPAN / 2
    else:
        low, high = -math.pi, math.pi
    return ObjectParts(
        mjcf_root=root,
        joint=obj.joint,
        sites=sites,
        attach_pos=(float(obj.pos[0]), float(obj.pos[1]), float(obj.pos[2])),
        attach_quat=mount_quat(obj),
        angle_range=(low, high),
    )


def _free(root: Any, obj: MjcfObject, model: Any, sites: dict[str, str]) -> ObjectParts:
    """A free state joint's object: its joint moves to the attachment frame (MuJoCo puts a free joint on top-level
    bodies only), placed where the mount puts the body, so the frame's pose is the body's pose.

    ``mjcf_check`` has made sure the file's worldbody holds that one body and nothing else (anything beside it would
    ride on the frame)."""
    import mujoco
    import numpy as np

    body = model.body(model.jnt_bodyid[model.joint(obj.joint).id])
    element = root.find("body", body.name)
    root.find("joint", obj.joint).remove()
    mount = np.asarray(mount_quat(obj), dtype=float)
    pos = np.zeros(3)
    mujoco.mju_rotVecQuat(pos, np.asarray(body.pos, dtype=float), mount)
    pos += np.asarray(obj.pos, dtype=float)
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, mount, np.asarray(body.quat, dtype=float))
    element.pos, element.quat = (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
    return ObjectParts(
        mjcf_root=root,
        joint=obj.joint,
        sites=sites,
        attach_pos=(float(pos[0]), float(pos[1]), float(pos[2])),
        attach_quat=(float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
        angle_range=(0.0, math.pi),  # the rotation angle to the goal orientation
        free=True,
    )
