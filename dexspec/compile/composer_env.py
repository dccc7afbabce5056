"""The spec as a ``dm_control.composer.Environment`` (dm_env API): the public face of a compiled task.

``build_env(spec)`` assembles the same MJCF as the batched ``SimVectorTask`` (same builders, same arena, same attach
order, checked against ``model.build`` when the environment is made) from small composer Entities: ``RobotEntity``
(the hand, or arm + hand) and ``ObjectEntity`` (valve, box or door) attached to an ``ArenaEntity``. ``SpecTask``
only wires them: its observables, reward and success call the very term functions of ``dexspec.core.terms``
(with a one-environment ``BatchState``), its actions go through the same ``ActionMapper`` and actuator
configuration, and its resets draw the initial angle exactly as ``SimVectorTask.reset(seed)`` does for N = 1. So a
policy sees the same numbers here, in the batched sampler and (through the gym adapter) in other libraries.

The model is compiled once (``recompile_mjcf_every_episode=False``); a reset is ``mj_resetData`` plus state writes.
Physics is stepped with ``mj_step`` (``legacy_step=False``), like ``mujoco.batch``; sites are brought up to date
after a control step only when a term reads them, as the batched task does. Open it in the viewer with
``from dm_control import viewer; viewer.launch(build_env(spec))``.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable
from dm_env import specs

from dexspec.compile.model import (
    DEFAULT_MAX_TIMESTEP,
    OBJECT_BUILDERS,
    ROBOT_BUILDERS,
    ModelInfo,
    _arena,
    _load_builder,
    build,
    timing,
)
from dexspec.compile.objects.base import ObjectParts
from dexspec.compile.randomize import Randomizer
from dexspec.compile.robots.base import RobotParts
from dexspec.core.actions import PD_MODES, ActionMapper, configure_actuators
from dexspec.core.terms import OBSERVATION_TERMS, BatchState, TermContext
from dexspec.core.terms.wiring import SpecTerms
from dexspec.schema.catalog import ROBOTS


class _PartEntity(composer.Entity):
    """An entity around an MJCF model a dexspec builder made (no geometry of its own)."""

    def _build(self, mjcf_root: mjcf.RootElement, name: str) -> None:  # type: ignore[override]
        mjcf_root.model = name
        self._mjcf_root = mjcf_root

    @property
    def mjcf_model(self) -> mjcf.RootElement:
        return self._mjcf_root


class ArenaEntity(_PartEntity):
    """Floor, light and camera (``model._arena``)."""


class RobotObservables(composer.Observables):
    """Raw robot features for users (disabled: the task's observation is the spec's terms)."""

    @composer.observable
    def joint_positions(self):
        return observable.MJCFFeature("qpos", self._entity.commanded_joints)

    @composer.observable
    def joint_velocities(self):
        return observable.MJCFFeature("qvel", self._entity.commanded_joints)

    @composer.observable
    def fingertip_positions(self):
        return observable.MJCFFeature("xpos", self._entity.fingertips)


class ObjectObservables(composer.Observables):
    """The object's sensing-servo angle as a raw feature (disabled by default)."""

    @composer.observable
    def hinge_angle(self):
        return observable.MJCFFeature("qpos", self._entity.hinge)


class RobotEntity(_PartEntity):
    """The robot of the spec; ``parts`` keeps the builder's names, ranges and gains."""

    def _build(self, parts: RobotParts) -> None:  # type: ignore[override]
        super()._build(parts.mjcf_root, "robot")
        self.parts = parts
        self.commanded_joints = [self._mjcf_root.find("joint", j) for j in parts.joint_names]
        self.fingertips = [self._mjcf_root.find("site", s) for s in parts.fingertip_sites]

    def _build_observables(self) -> RobotObservables:
        return RobotObservables(self)


class ObjectEntity(_PartEntity):
    """The object of the spec; its state hinge is ``parts.joint``."""

    def _build(self, parts: ObjectParts) -> None:  # type: ignore[override]
        super()._build(parts.mjcf_root, "object")
        self.parts = parts
        self.hinge = self._mjcf_root.find("joint", parts.joint)

    def _build_observables(self) -> ObjectObservables:
        return ObjectObservables(self)


class _OneModel:
    """What ``Randomizer`` needs of a ``mujoco.batch.Batch``, for one model: (1, ...) views of its arrays."""

    nsim = 1

    def __init__(self, model):
        self.model = model

    def expand(self, name: str) -> np.ndarray:
        return getattr(self.model, name)[None]


class SpecTask(composer.Task):
    """Wires robot and object entities to the spec's terms; holds nothing the batched task does not."""

    def __init__(self, spec, seed: int | None = None):
        self.spec = spec
        robot = _load_builder(ROBOT_BUILDERS, "robot", spec.robot.type)(spec)
        obj = _load_builder(OBJECT_BUILDERS, "object", spec.object.type)(spec)
        self._arena = ArenaEntity(_arena(spec.name.replace("/", "_")), spec.name.replace("/", "_"))
        for key, value in obj.option.items():
            setattr(self._arena.mjcf_model.option, key, value)
        self.object = ObjectEntity(obj)
        self.robot = RobotEntity(robot)
        # Same order and frames as model.build, so the compiled model is the batched task's model.
        frame = self._arena.attach(self.object)
        frame.pos, frame.quat = obj.attach_pos, obj.attach_quat
        frame = self._arena.attach(self.robot)
        frame.pos, frame.quat = robot.attach_pos, robot.attach_quat
        limit = min(DEFAULT_MAX_TIMESTEP, getattr(robot, "max_timestep", DEFAULT_MAX_TIMESTEP), obj.max_timestep)
        timestep, self.frame_skip = timing(spec.robot.control_rate, limit)
        self.set_timesteps(control_timestep=timestep * self.frame_skip, physics_timestep=timestep)
        self.info = ModelInfo(
            root=self._arena.mjcf_model,
            robot=robot,
            object=obj,
            timestep=timestep,
            frame_skip=self.frame_skip,
            joint_names=tuple("robot/" + j for j in robot.joint_names),
            actuator_names=tuple("robot/" + a for a in robot.actuator_names),
            object_joint="object/" + obj.joint,
            sites={
                **{r: "robot/" + s for r, s in robot.sites.items()},
                **{r: "object/" + s for r, s in obj.sites.items()},
            },
            fingertip_sites=tuple("robot/" + s for s in robot.fingertip_sites),
        )
        self.seed = spec.seed if seed is None else int(seed)
        self._episodes = 0
        self._next: tuple[int, float | None] | None = None

        catalog = {j.name: (j.low, j.high) for j in ROBOTS[spec.robot.type].joints}
        self.ctx = TermContext(
            joint_names=robot.joint_names,
            joint_range=np.array(
                [catalog.get(j, tuple(r)) for j, r in zip(robot.joint_names, robot.ctrl_range, strict=True)]
            ),
            max_velocity=robot.max_velocity,
            object_angle_range=obj.angle_range,
            goal=float(spec.goal.angle),
        )
        self.terms = SpecTerms(spec, self.ctx)
        self.obs_terms = self.terms.observation_terms
        self.reward_term_names = self.terms.reward_names
        self._roles = self.terms.require_sites(self.info.sites)
        self.action_size = len(robot.joint_names)
        self.obs_noise, self.act_noise = spec.observation.noise, spec.action.noise
        self.mapper = ActionMapper(
            spec.action.mode,
            spec.action.scale,
            timestep * self.frame_skip,
            robot.ctrl_range,
            robot.max_velocity,
            robot.max_torque,
            1,
        )
        self._rng = np.random.default_rng(self.seed)
        self._last_action = np.zeros((1, self.action_size))
        self._initial = np.zeros(1)
        self._state: BatchState | None = None
        self.reward_terms = np.zeros(len(self.reward_term_names))  # weighted, columns in reward_term_names
        self.success_signals: list[float] = []

        self._observables = OrderedDict()
        for name in self.obs_terms:
            term = OBSERVATION_TERMS[name]
            # Evaluated once a control step (after after_step), never on the substeps in between.
            obs = observable.Generic(
                lambda physics, fn=term.fn: fn(self.state(physics))[0], update_interval=self.frame_skip
            )
            span = np.asarray(term.span(self.ctx), dtype=float)
            obs.corruptor = lambda value, random_state, span=span: self._corrupt(value, span)
            obs.enabled = True
            self._observables[name] = obs

    # ------------------------------------------------------------ composer hooks

    @property
    def root_entity(self) -> ArenaEntity:
        return self._arena

    @property
    def task_observables(self):
        return self._observables

    def after_compile(self, physics, random_state) -> None:
        m = physics.model.ptr
        parts = self.info.robot
        self.act_ids = np.array([m.actuator(a).id for a in self.info.actuator_names], dtype=int)
        self.qpos_idx = np.array([m.jnt_qposadr[m.joint(j).id] for j in self.info.joint_names], dtype=int)
        self.dof_idx = np.array([m.jnt_dofadr[m.joint(j).id] for j in self.info.joint_names], dtype=int)
        self.obj_qpos = int(m.jnt_qposadr[m.joint(self.info.object_joint).id])
        self.site_ids = {r: m.site(self.info.sites[r]).id for r in self._roles}
        configure_actuators(
            m, self.act_ids, self.spec.action.mode, parts.ctrl_range, parts.kp, parts.kd, parts.max_torque
        )
        self.randomizer = Randomizer(self.spec, m, _OneModel(m), self.act_ids, self.spec.action.mode in PD_MODES)
        self._default_qpos = m.qpos0.copy()
        self._default_qpos[self.qpos_idx] = parts.default_qpos

    def action_spec(self, physics):
        names = "\t".join(self.info.joint_names)
        return specs.BoundedArray((self.action_size,), np.float64, -1.0, 1.0, name=names)

    def initialize_episode(self, physics, random_state) -> None:
        # Episode 0 uses the task's seed, exactly like SimVectorTask.reset(seed); later ones draw theirs, unless
        # start_next_episode() chose one.
        init_angle = None
        if self._next is not None:
            (seed, init_angle), self._next = self._next, None
        elif self._episodes == 0:
            seed = self.seed
        else:
            seed = int(random_state.randint(2**31 - 1))
        self.reset_episode(physics, seed, init_angle)

    def start_next_episode(self, seed: int, init_angle: float | None = None) -> None:
        """Make the environment's next reset behave like ``SimVectorTask.reset(seed, init_angle)``."""
        self._next = (int(seed), init_angle)

    def reset_episode(self, physics, seed: int, init_angle: float | None = None) -> None:
        """The batched reset for one environment (called inside the environment's reset context)."""
        self._episodes += 1
        self._rng = np.random.default_rng(seed)
        if self.randomizer.active:
            self.randomizer.apply(self._rng)
        lo, hi = self.spec.object.initial_angle.low, self.spec.object.initial_angle.high
        angle = np.full(1, float(init_angle)) if init_angle is not None else self._rng.uniform(lo, hi, size=1)
        d = physics.data
        d.qpos[:] = self._default_qpos
        d.qpos[self.obj_qpos] = angle[0]
        self._initial = angle.copy()
        d.ctrl[:] = 0.0
        d.ctrl[self.act_ids] = self.mapper.reset(d.qpos[self.qpos_idx][None])[0]
        self._last_action[:] = 0.0
        self._state = None
        self.reward_terms = np.zeros(len(self.reward_term_names))
        self.success_signals = []

    def before_step(self, physics, action, random_state) -> None:
        a = np.clip(np.asarray(action, dtype=float).reshape(1, self.action_size), -1.0, 1.0)
        applied = a
        if self.act_noise > 0:
            noise = self._rng.uniform(-2 * self.act_noise, 2 * self.act_noise, size=a.shape)
            applied = np.clip(a + noise, -1.0, 1.0)
        physics.data.ctrl[self.act_ids] = self.mapper(applied)[0]
        self._pending = a

    def after_step(self, physics, random_state) -> None:
        import mujoco

        if self._roles:
            mujoco.mj_kinematics(physics.model.ptr, physics.data.ptr)
        self._last_action[:] = self._pending
        self._state = None
        state = self.state(physics)
        self.reward_terms = self.terms.rewards(state, self._pending)[0]
        self.success_signals.append(float(self.terms.signal(state)[0]))

    def get_reward(self, physics) -> float:
        return float(self.reward_terms.sum())

    def get_discount(self, physics) -> float:
        return 1.0

    # ------------------------------------------------------------ shared with the batched task

    def state(self, physics) -> BatchState:
        """The one-environment ``BatchState`` every term reads (cached until the next step or reset)."""
        if self._state is None:
            d = physics.data
            self._state = BatchState(
                qpos=d.qpos[self.qpos_idx][None].copy(),
                qvel=d.qvel[self.dof_idx][None].copy(),
                object_angle=np.array([d.qpos[self.obj_qpos]]),
                object_initial=self._initial.copy(),
                goal=self.ctx.goal,
                last_action=self._last_action.copy(),
                sites={r: d.site_xpos[i][None].copy() for r, i in self.site_ids.items()},
            )
        return self._state

    def _corrupt(self, value: np.ndarray, span: np.ndarray) -> np.ndarray:
        if self.obs_noise <= 0:
            return value
        return value + self._rng.uniform(-1.0, 1.0, size=np.shape(value)) * self.obs_noise * span

    def observation_vector(self, observation: dict) -> np.ndarray:
        """The flat observation in the batched task's order (term by term, as in ``observation_names``)."""
        return np.concatenate([np.ravel(observation[name]) for name in self.obs_terms])

    def episode_success(self) -> bool:
        """The spec's success criterion over the steps of the current episode so far."""
        if not self.success_signals:
            return False
        return bool(self.terms.episode_success(np.asarray(self.success_signals)[:, None])[0])

    def set_noise(self, observation: float, action: float) -> None:
        self.obs_noise, self.act_noise = self.terms.check_noise(observation, action)


def build_env(spec, seed: int | None = None, time_limit: float | None = None) -> composer.Environment:
    """The spec's composer environment; episodes last ``algorithm.horizon`` control steps unless told otherwise.

    The first episode after construction starts like ``SimVectorTask.reset(seed)`` with ``seed`` (default: the
    spec's), so the two paths can be compared step by step.
    """
    task = SpecTask(spec, seed=seed)
    period = task.control_timestep
    if time_limit is None:
        # Half a step short of the horizon, so float time lands the last step exactly on the horizon.
        time_limit = (spec.algorithm.horizon - 0.5) * period
    env = composer.Environment(
        task,
        time_limit=time_limit,
        random_state=np.random.RandomState(task.seed),
        recompile_mjcf_every_episode=False,
        strip_singleton_obs_buffer_dim=True,
        legacy_step=False,
    )
    return env


def same_model_as_batched(spec) -> bool:
    """Whether the composer assembly writes the same MJCF as ``model.build`` (the batched task's model)."""
    task = SpecTask(spec)
    return task.root_entity.mjcf_model.to_xml_string() == build(spec).root.to_xml_string()
