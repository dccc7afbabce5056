"""Assemble arena + robot + object into one MJCF model, through the catalogue's asset registry.

``build_mjcf(spec)`` returns the dm_control ``mjcf.RootElement`` (``dexspec compile --mjcf`` writes it, the composer
environment and the batched task both compile it), ``build_model(spec)`` the compiled ``mujoco.MjModel`` and
``build(spec)`` both plus the prefixed names every consumer needs (``ModelInfo``), so nobody re-derives names.

Robot and object modules are imported lazily by the dotted path the catalogue registers for the spec's type
(``schema/catalog.py``, ``register_asset``: the paper's shipped assets and the MJCF-file types alike): an entry whose
module is missing gives a clear error naming it, and importing ``dexspec.compile`` never imports every robot.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from dexspec.compile.objects.base import ObjectParts
from dexspec.compile.robots.base import RobotParts
from dexspec.core.task import TaskError
from dexspec.core.task_core import TaskCore
from dexspec.schema.catalog import ASSETS
from dexspec.schema.robot_description import describe

if TYPE_CHECKING:
    import mujoco
    from dm_control import mjcf

    from dexspec.schema.models import Spec

ROBOT_PREFIX = "robot/"
OBJECT_PREFIX = "object/"
DEFAULT_MAX_TIMESTEP = 0.01  # seconds; the largest physics step the contacts of our models are stable at


class ModelBuildError(TaskError):
    """The spec asks for a robot or object whose builder is missing or broken (a plugin's generator that fails to
    import, say): a TaskError, so `dexspec run` ends on its one line and the next step, not a traceback."""


@dataclass
class ModelInfo:
    """The assembled model and the names and numbers that the task, CLI and renderers share."""

    root: mjcf.RootElement
    robot: RobotParts
    object: ObjectParts
    timestep: float  # physics step, seconds
    frame_skip: int  # physics steps per control step; timestep * frame_skip == control period exactly
    joint_names: tuple[str, ...]  # prefixed ("robot/f0_base"), action order
    actuator_names: tuple[str, ...]  # prefixed, action order
    object_joint: str  # prefixed
    sites: dict[str, str]  # role -> prefixed site name (robot's and object's roles together)
    fingertip_sites: tuple[str, ...]  # prefixed


def builders(kind: str) -> dict[str, str]:
    """Type name -> builder module of the registered assets of one kind ("robot" or "object")."""
    return {a.name: a.builder for a in ASSETS.values() if a.kind == kind}


def _load_builder(registry: dict[str, str], kind: str, name: str):
    if name not in registry:
        raise ModelBuildError(f"no {kind} builder for '{name}' (known: {', '.join(registry)})")
    path = registry[name]
    asset = ASSETS.get((kind, name))
    package, params = (asset.package, asset.params) if asset is not None else ("dexspec", None)
    plugin = package != "dexspec"  # an asset plugin's module (schema/asset_plugins.py)
    try:
        module = importlib.import_module(path)
    except Exception as err:
        if isinstance(err, ModuleNotFoundError) and err.name == path:
            raise ModelBuildError(f"{kind} '{name}' is not implemented yet (module {path} does not exist)") from err
        if not plugin:
            raise
        # a plugin's own code failed: one line naming its package, not dexspec's traceback
        raise ModelBuildError(f"{kind} type '{name}' ({package}): importing {path} failed: {err}") from err
    if not hasattr(module, "build"):
        raise ModelBuildError(f"{kind} module {path} has no build(spec) function")
    declared = getattr(module, "PARAMS", None)
    if plugin and params is not None and isinstance(declared, dict) and set(declared) != set(params):
        raise ModelBuildError(
            f"{kind} type '{name}' ({package}): {path}.PARAMS ({', '.join(declared)}) differ from the params "
            f"of its facts file ({', '.join(params)}, what validate checked); make them the same"
        )
    return module.build


def timing(control_rate: float, max_timestep: float) -> tuple[float, int]:
    """Physics timestep and frame skip with ``timestep * frame_skip == 1 / control_rate`` (to rounding)."""
    period = 1.0 / control_rate
    frame_skip = max(1, math.ceil(period / max_timestep - 1e-9))
    return period / frame_skip, frame_skip


def exact_timing(control_rate: float, timestep: float) -> tuple[float, int]:
    """``sim.timestep``'s timing: the frame skip that step gives, the step recomputed from it so that ``timestep *
    frame_skip`` is the control period to rounding, as `timing`'s is."""
    period = 1.0 / control_rate
    frame_skip = max(1, round(period / timestep))
    return period / frame_skip, frame_skip


def _arena(model_name: str) -> mjcf.RootElement:
    from dm_control import mjcf

    root: Any = mjcf.RootElement(model=model_name)  # Any: MJCF children are made at runtime
    root.compiler.angle = "radian"
    root.option.integrator = "implicitfast"
    root.option.cone = "pyramidal"
    root.visual.headlight.ambient = (0.4, 0.4, 0.4)
    root.visual.headlight.diffuse = (0.6, 0.6, 0.6)
    root.visual.__getattr__("global").offwidth = 1280
    root.visual.__getattr__("global").offheight = 720
    root.asset.add(
        "texture",
        name="grid",
        type="2d",
        builtin="checker",
        rgb1=(0.2, 0.3, 0.4),
        rgb2=(0.1, 0.2, 0.3),
        width=256,
        height=256,
    )
    root.asset.add("material", name="grid", texture="grid", texrepeat=(8, 8), reflectance=0.1)
    root.worldbody.add("light", name="top", pos=(0, 0, 1.5), dir=(0, 0, -1), directional=False)
    root.worldbody.add(
        "geom", name="floor", type="plane", size=(1, 1, 0.05), material="grid", condim=3, friction=(1.0, 0.005, 0.0001)
    )
    root.worldbody.add("camera", name="front", pos=(0.0, -0.55, 0.45), xyaxes=(1, 0, 0, 0, 0.6, 0.8))
    return root


Attach = Callable[[str, "mjcf.RootElement", "RobotParts | ObjectParts"], "mjcf.Element"]


def _attach_mjcf(kind: str, arena: mjcf.RootElement, parts: RobotParts | ObjectParts) -> mjcf.Element:
    return arena.attach(parts.mjcf_root)


def build_object(spec: Spec) -> ObjectParts:
    """The spec's object alone (its MJCF element, state range, sites): what the hardware task needs of it."""
    return _load_builder(builders("object"), "object", spec.object.type)(spec)


def build(spec: Spec, attach: Attach = _attach_mjcf) -> ModelInfo:
    """Build robot and object through the registries and attach them to a fresh arena.

    ``attach(kind, arena, parts)`` attaches one part ("object", then "robot") and returns its attachment frame; the
    composer environment passes one that wraps each part in a composer Entity, so both paths assemble one model in
    one place.
    """
    robot = _load_builder(builders("robot"), "robot", spec.robot.type)(spec)
    obj = _load_builder(builders("object"), "object", spec.object.type)(spec)
    root: Any = _arena(spec.name.replace("/", "_"))
    for key, value in obj.option.items():
        setattr(root.option, key, value)
    robot.mjcf_root.model = ROBOT_PREFIX.rstrip("/")
    obj.mjcf_root.model = OBJECT_PREFIX.rstrip("/")
    obj_frame: Any = attach("object", root, obj)  # an attachment frame: pos/quat made at runtime
    obj_frame.pos, obj_frame.quat = obj.attach_pos, obj.attach_quat
    free = obj_frame.add("freejoint", name=obj.joint) if obj.free else None  # on the frame: objects/base.py
    robot_frame: Any = attach("robot", root, robot)
    robot_frame.pos, robot_frame.quat = robot.attach_pos, robot.attach_quat
    max_dt = min(DEFAULT_MAX_TIMESTEP, robot.max_timestep, obj.max_timestep)
    if spec.sim.timestep is None:  # the default: the largest stable step that divides the control period
        timestep, frame_skip = timing(spec.robot.control_rate, max_dt)
    else:  # the spec's own step (validated: the control period is a whole multiple of it)
        timestep, frame_skip = exact_timing(spec.robot.control_rate, spec.sim.timestep)
    root.option.timestep = timestep
    sites = {role: ROBOT_PREFIX + name for role, name in robot.sites.items()}
    sites.update({role: OBJECT_PREFIX + name for role, name in obj.sites.items()})
    return ModelInfo(
        root=root,
        robot=robot,
        object=obj,
        timestep=timestep,
        frame_skip=frame_skip,
        joint_names=tuple(ROBOT_PREFIX + j for j in robot.joint_names),
        actuator_names=tuple(ROBOT_PREFIX + a for a in robot.actuator_names),
        object_joint=OBJECT_PREFIX + obj.joint if free is None else free.full_identifier,
        sites=sites,
        fingertip_sites=tuple(ROBOT_PREFIX + s for s in robot.fingertip_sites),
    )


def task_core(spec: Spec, info: ModelInfo, num_envs: int) -> TaskCore:
    """The simulated task's core: term ranges from the robot's physical joint ranges (the catalogue's, where it
    has the joint) and the actuators' command ranges, gains and limits from the robot builder."""
    parts = info.robot
    physical = {j.name: (j.low, j.high) for j in describe(spec).joints}
    joint_range = np.array(
        [physical.get(j, tuple(r)) for j, r in zip(parts.joint_names, parts.ctrl_range, strict=True)], dtype=float
    )
    return TaskCore(
        spec,
        num_envs=num_envs,
        control_period=info.timestep * info.frame_skip,
        joint_names=parts.joint_names,
        joint_range=joint_range,
        ctrl_range=parts.ctrl_range,
        max_velocity=parts.max_velocity,
        max_torque=parts.max_torque,
        object_angle_range=info.object.angle_range,
        object_pose0=(*info.object.attach_pos, *info.object.attach_quat) if info.object.free else None,
    )


def build_mjcf(spec: Spec) -> mjcf.RootElement:
    """The assembled MJCF of the spec (arena + robot + object)."""
    return build(spec).root


def compile_model(info: ModelInfo) -> mujoco.MjModel:
    """Compile an assembled model with its assets, through MuJoCo directly (no dm_control Physics)."""
    import mujoco

    return mujoco.MjModel.from_xml_string(info.root.to_xml_string(), assets=info.root.get_assets())


def build_model(spec: Spec) -> mujoco.MjModel:
    """The compiled ``mujoco.MjModel`` of the spec."""
    return compile_model(build(spec))


def joint_qpos_index(model: mujoco.MjModel, names: tuple[str, ...]) -> np.ndarray:
    """qpos addresses of hinge/slide joints, by prefixed name."""
    return np.array([model.jnt_qposadr[model.joint(n).id] for n in names], dtype=int)


def object_qpos_index(model: mujoco.MjModel, joint: str) -> int | np.ndarray:
    """qpos address of the object's state joint: an int for a hinge or slide, the (7,) pose addresses of a free one
    (the task core reads and writes its pose where a hinge's angle goes)."""
    j = model.joint(joint).id
    adr = int(model.jnt_qposadr[j])
    return np.arange(adr, adr + 7) if int(model.jnt_type[j]) == 0 else adr  # 0: mjJNT_FREE


def joint_dof_index(model: mujoco.MjModel, names: tuple[str, ...]) -> np.ndarray:
    """dof addresses of hinge/slide joints, by prefixed name."""
    return np.array([model.jnt_dofadr[model.joint(n).id] for n in names], dtype=int)
