"""The spec as a ``dm_control.composer.Environment`` (dm_env API): the public face of a compiled task.

``build_env(spec)`` assembles the batched ``SimVectorTask``'s MJCF through ``model.build`` itself, whose attach step
here wraps each part in a small composer Entity: ``RobotEntity`` (the hand, or arm + hand) and ``ObjectEntity``
(the spec's object) attached to an ``ArenaEntity``. ``SpecTask`` only wires them to the spec's ``TaskCore``
(``dexspec.core.task_core``), the one the batched and hardware tasks hold too: observables, reward and success
are its term functions on a one-environment ``BatchState``, actions go through its ``ActionMapper`` and noise, and
resets draw the initial angle exactly as ``SimVectorTask.reset(seed)`` does for N = 1. So a policy sees the same
numbers here, in the batched sampler and (through the gym adapter) in other libraries.

The model is compiled once (``recompile_mjcf_every_episode=False``); a reset is ``mj_resetData`` plus state writes.
Physics is stepped with ``mj_step`` (``legacy_step=False``), like ``mujoco.batch``; sites are brought up to date
after a control step only when a term reads them, as the batched task does. Open it in the viewer with
``from dm_control import viewer; viewer.launch(build_env(spec))``.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import TYPE_CHECKING

import numpy as np
from dm_control import composer, mjcf
from dm_control.composer.observation import observable
from dm_env import specs

from dexspec.compile.model import ModelInfo, build, object_qpos_index, task_core
from dexspec.compile.objects.base import ObjectParts
from dexspec.compile.randomize import Randomizer
from dexspec.compile.robots.base import RobotParts
from dexspec.core.actions import PD_MODES, ProfileVelocity, configure_actuators
from dexspec.core.terms import OBSERVATION_TERMS, BatchState

if TYPE_CHECKING:
    from dexspec.schema import Spec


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
    """Wires robot and object entities to the spec's task core; holds nothing the batched task does not."""

    def __init__(self, spec, seed: int | None = None):
        self.spec = spec
        self._arena: ArenaEntity | None = None
        self.info: ModelInfo = build(spec, attach=self._attach)  # the batched task's assembly, with entities
        self.frame_skip = self.info.frame_skip
        self.set_timesteps(control_timestep=self.info.timestep * self.frame_skip, physics_timestep=self.info.timestep)
        self.seed = spec.seed if seed is None else int(seed)
        self._episodes = 0
        self._next: tuple[int, float | None] | None = None
        self.core = task_core(spec, self.info, num_envs=1)
        self.obs_terms = self.core.terms.observation_terms
        self.reward_term_names = self.core.reward_term_names
        self._roles = self.core.terms.require_sites(self.info.sites)
        self.action_size = self.core.action_size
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
            span = np.asarray(term.span(self.core.ctx), dtype=float)
            obs.corruptor = lambda value, random_state, span=span: self._corrupt(value, span)
            obs.enabled = True
            self._observables[name] = obs

    def _attach(self, kind: str, arena: mjcf.RootElement, parts: RobotParts | ObjectParts) -> mjcf.Element:
        """``model.build``'s attach step, through composer Entities (so the compiled model is the batched one)."""
        if self._arena is None:
            self._arena = ArenaEntity(arena, arena.model)
        entity = ObjectEntity(parts) if kind == "object" else RobotEntity(parts)
        setattr(self, kind, entity)
        return self._arena.attach(entity)

    # ------------------------------------------------------------ composer hooks

    @property
    def root_entity(self) -> ArenaEntity:
        assert self._arena is not None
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
        self.obj_qpos = object_qpos_index(m, self.info.object_joint)
        self.site_ids = {r: m.site(self.info.sites[r]).id for r in self._roles}
        configure_actuators(
            m,
            self.act_ids,
            self.spec.action.mode,
            parts.ctrl_range,
            parts.kp,
            parts.kd,
            parts.max_torque,
            parts.no_load_speed,
        )
        self.randomizer = Randomizer(self.spec, m, _OneModel(m), self.act_ids, self.spec.action.mode in PD_MODES)
        self.profile = ProfileVelocity(parts.profile_velocity, self.info.timestep, 1)  # as SimVectorTask
        self._ramp = self.spec.action.mode in PD_MODES and self.profile.active
        self._anchor = self._ramp and self.spec.robot.anchors_goals_to_measured
        self._goal = np.zeros((1, len(self.act_ids)))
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
        randomize = self.randomizer.apply if self.randomizer.active else None
        angle = self.core.begin_episode(seed, init_angle, randomize)
        d = physics.data
        d.qpos[:] = self._default_qpos
        d.qpos[self.obj_qpos] = angle[0]
        d.ctrl[:] = 0.0
        d.ctrl[self.act_ids] = self.core.start_controls(d.qpos[self.qpos_idx])[0]
        self.profile.reset(d.ctrl[self.act_ids][None])
        self._state = None
        self.reward_terms = np.zeros(len(self.reward_term_names))
        self.success_signals = []

    def before_step(self, physics, action, random_state) -> None:
        self._pending, controls = self.core.act(action)
        if self._anchor:  # as SimVectorTask: goals within one control step of the measured angles
            period = self.info.timestep * self.info.frame_skip
            controls = self.profile.anchor(controls, physics.data.qpos[self.qpos_idx][None], period)
        self._goal[:] = controls
        if not self._ramp:
            physics.data.ctrl[self.act_ids] = controls[0]

    def before_substep(self, physics, action, random_state) -> None:
        if self._ramp:  # the servos' set points ramp at their profile velocity, one physics step at a time
            physics.data.ctrl[self.act_ids] = self.profile.substeps(self._goal, 1)[0, 0]

    def after_step(self, physics, random_state) -> None:
        import mujoco

        if self._roles:
            mujoco.mj_kinematics(physics.model.ptr, physics.data.ptr)
        self.core.last_action[:] = self._pending
        self._state = None
        state = self.state(physics)
        self.reward_terms = self.core.terms.rewards(state, self._pending)[0]
        self.success_signals.append(float(self.core.terms.signal(state)[0]))

    def get_reward(self, physics) -> float:
        return float(self.reward_terms.sum())

    def get_discount(self, physics) -> float:
        return 1.0

    # ------------------------------------------------------------ shared with the batched task

    def state(self, physics) -> BatchState:
        """The one-environment ``BatchState`` every term reads (cached until the next step or reset)."""
        if self._state is None:
            d = physics.data
            sites = {r: d.site_xpos[i] for r, i in self.site_ids.items()}
            self._state = self.core.state(d.qpos[self.qpos_idx], d.qvel[self.dof_idx], d.qpos[self.obj_qpos], sites)
        return self._state

    def _corrupt(self, value: np.ndarray, span: np.ndarray) -> np.ndarray:
        noise = self.core.obs_noise
        if noise <= 0:
            return value
        return value + self.core.rng.uniform(-1.0, 1.0, size=np.shape(value)) * noise * span

    def observation_vector(self, observation: dict) -> np.ndarray:
        """The flat observation in the batched task's order (term by term, as in ``observation_names``)."""
        return np.concatenate([np.ravel(observation[name]) for name in self.obs_terms])

    def episode_success(self) -> bool:
        """The spec's success criterion over the steps of the current episode so far."""
        if not self.success_signals:
            return False
        return bool(self.core.episode_success(np.asarray(self.success_signals)[:, None])[0])

    def set_noise(self, observation: float, action: float) -> None:
        self.core.set_noise(observation, action)


def build_env(spec: Spec, seed: int | None = None, time_limit: float | None = None) -> composer.Environment:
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
