"""The one task core: everything a spec says about a task that does not depend on where the physics happens.

A backend (the batched MuJoCo task, the composer environment, the Dynamixel robot) only reads and writes physical
state: joint angles and velocities, the object angle, site positions, actuator controls. The core owns the rest,
once: the term wiring (`SpecTerms`), the action mapping and its integrators, action and observation noise, the
random generator of an episode, the start-angle draw, the previous action, and the assembly of a `StepResult`.
So a change to how a spec becomes numbers is one change, and the three backends cannot drift apart.

The plant effects of ``spec.randomization`` that are not model parameters live here too, so every backend has them:
``action_latency`` (a delay line of controls: the plant applies the controls of ``latency`` steps ago, the first
steps of an episode the start controls) and ``deadband`` (PD modes: `dexspec.core.actions.deadband_goal` against
the latest joint reading the core saw). Both off (0) leave the controls untouched.

A backend's step is::

    action, controls = core.act(action)        # clip, noise, map onto the action mode
    ... write controls, advance physics, read state ...
    return core.finish_step(action, qpos, qvel, object_angle, sites)
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from dexspec.core.actions import PD_MODES, ActionMapper, deadband_goal
from dexspec.core.metrics import joint_limit_margin
from dexspec.core.task import StepResult
from dexspec.core.terms import BatchState, TermContext
from dexspec.core.terms.pose import POSE_SIZE, rotation_angle, start_poses
from dexspec.core.terms.wiring import SpecTerms


class TaskCore:
    """The spec's wiring for ``num_envs`` episodes in lock-step (see the module docstring)."""

    def __init__(
        self,
        spec,
        num_envs: int,
        control_period: float,
        joint_names: tuple[str, ...],
        joint_range: np.ndarray,
        ctrl_range: np.ndarray,
        max_velocity: np.ndarray,
        max_torque: np.ndarray,
        object_angle_range: tuple[float, float],
        object_pose0: tuple[float, ...] | None = None,
    ):
        self.spec = spec
        self.num_envs = num_envs
        # A free state joint: the backend reads and writes its (N, 7) pose where a hinge's angle goes; the core
        # turns it into the pose terms' state, the object angle being the rotation angle to the goal orientation.
        self.pose0 = None if object_pose0 is None else np.asarray(object_pose0, dtype=float)
        self.goal_orientation = None if self.pose0 is None else np.asarray(spec.goal.quaternion, dtype=float)
        self.ctx = TermContext(
            joint_names=tuple(joint_names),
            joint_range=np.asarray(joint_range, dtype=float),
            max_velocity=np.asarray(max_velocity, dtype=float),
            object_angle_range=object_angle_range,
            goal=0.0 if self.pose0 is not None else float(spec.goal.fixed),
        )
        self.goal: float | np.ndarray = self.ctx.goal  # (N,) once drawn per episode (goal.range)
        self.terms = SpecTerms(spec, self.ctx)
        self.mapper = ActionMapper(
            spec.action.mode, spec.action.scale, control_period, ctrl_range, max_velocity, max_torque, num_envs
        )
        self.action_size = len(joint_names)
        self.obs_noise, self.act_noise = spec.observation.noise, spec.action.noise
        self.rng = np.random.default_rng(spec.seed)
        self.last_action = np.zeros((num_envs, self.action_size))
        self.initial = np.zeros(num_envs)  # the object angle each episode started at
        plant = spec.randomization
        self.latency = int(plant.action_latency)
        self.deadband = float(plant.deadband) if spec.action.mode in PD_MODES else 0.0
        self._delayed: deque[np.ndarray] = deque()  # controls on their way to the plant, oldest first
        self._qpos = np.zeros((num_envs, self.action_size))  # the latest joint reading (the deadband's reference)

    # ------------------------------------------------------------ what the task interface exposes

    @property
    def observation_names(self) -> tuple[str, ...]:
        return self.terms.observation_names

    @property
    def observation_size(self) -> int:
        return self.terms.observation_size

    @property
    def reward_term_names(self) -> tuple[str, ...]:
        return self.terms.reward_names

    # ------------------------------------------------------------ an episode

    def begin_episode(
        self,
        seed: int,
        init_angle: float | np.ndarray | None = None,
        randomize: Callable[[np.random.Generator], object] | None = None,
    ) -> np.ndarray:
        """Reseed, let the backend draw its physics randomization, draw the start angles: (N,) radians.

        A free object's start is its model pose turned about the vertical by the drawn angle: (N, 7) poses.

        The order of draws (randomization first, then the start angle, then a ``goal.range`` goal) is part of the
        seed's meaning: the same seed gives the same episode on every backend, and a fixed goal draws nothing.
        """
        self.rng = np.random.default_rng(seed)
        if randomize is not None:
            randomize(self.rng)
        start = self.spec.object.initial_state
        if init_angle is not None:
            # one angle for every env, or one per env (a robustness sweep gives each rollout its own start)
            angle = np.broadcast_to(np.asarray(init_angle, dtype=float), (self.num_envs,)).copy()
        else:
            angle = self.rng.uniform(start.low, start.high, size=self.num_envs)
        if self.pose0 is not None:
            poses = start_poses(self.pose0, angle)
            assert self.goal_orientation is not None
            self.initial = rotation_angle(poses[:, 3:], self.goal_orientation)
            self.last_action[:] = 0.0
            return poses
        self.initial = angle.copy()
        drawn = self.spec.goal.drawn
        if drawn is not None:  # ROBEL's random-goal turn: a new goal each episode, drawn after the start angle
            self.goal = self.rng.uniform(drawn[0], drawn[1], size=self.num_envs)
        self.last_action[:] = 0.0
        return angle

    def start_controls(self, qpos: np.ndarray) -> np.ndarray:
        """(N, n) controls that hold the reset pose; restarts the action integrators (and the latency's delay line,
        filled with these controls) from it."""
        qpos = np.asarray(qpos, dtype=float).reshape(self.num_envs, self.action_size)
        controls = self.mapper.reset(qpos)
        if self.latency:
            self._delayed = deque(controls.copy() for _ in range(self.latency))
        if self.deadband:
            self._qpos = qpos.copy()
        return controls

    def act(self, action: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(clipped action, controls): the policy's action in [-1, 1], and the controls of its noisy execution."""
        a = np.clip(np.asarray(action, dtype=float).reshape(self.num_envs, self.action_size), -1.0, 1.0)
        applied = a
        if self.act_noise > 0:
            noise = self.rng.uniform(-2 * self.act_noise, 2 * self.act_noise, size=a.shape)
            applied = np.clip(a + noise, -1.0, 1.0)
        return a, self._plant(self.mapper(applied))

    def _plant(self, controls: np.ndarray) -> np.ndarray:
        """The controls the plant applies this step: delayed by ``latency`` steps, then through the deadband."""
        if self.latency:
            self._delayed.append(controls.copy())  # the mapper reuses its buffers
            controls = self._delayed.popleft()
        if self.deadband:
            controls = deadband_goal(controls, self._qpos, self.deadband)
        return controls

    def state(
        self,
        qpos: np.ndarray,
        qvel: np.ndarray,
        object_angle: np.ndarray | float,
        sites: dict[str, np.ndarray] | None = None,
    ) -> BatchState:
        """The `BatchState` every term reads, from a backend's readings (copied: backends reuse their buffers).

        ``object_angle``: (N,), or a float for a one-environment backend (the robot). The joint angles are kept as
        the latest reading, which the deadband compares the next goal with."""
        qpos = np.array(qpos, dtype=float).reshape(self.num_envs, self.action_size)
        if self.deadband:
            self._qpos = qpos.copy()
        pose = None
        if self.pose0 is not None:  # a free object's (N, 7) pose; its scalar state is the angle to the goal
            pose = np.array(object_angle, dtype=float).reshape(self.num_envs, POSE_SIZE)
            assert self.goal_orientation is not None
            object_angle = rotation_angle(pose[:, 3:], self.goal_orientation)
        return BatchState(
            qpos=qpos,
            qvel=np.array(qvel, dtype=float).reshape(self.num_envs, self.action_size),
            object_angle=np.array(object_angle, dtype=float).reshape(self.num_envs),
            object_initial=self.initial,
            goal=self.goal,
            last_action=self.last_action.copy(),
            sites={role: np.array(xyz, dtype=float).reshape(self.num_envs, 3) for role, xyz in (sites or {}).items()},
            object_pose=pose,
            goal_orientation=self.goal_orientation,
        )

    def observe(self, state: BatchState) -> np.ndarray:
        """(N, obs_dim): the observed terms plus the spec's (or `set_noise`'s) observation noise."""
        return self.terms.observe(state, self.obs_noise, self.rng)

    def finish_step(
        self,
        action: np.ndarray,
        qpos: np.ndarray,
        qvel: np.ndarray,
        object_angle: np.ndarray | float,
        sites: dict[str, np.ndarray] | None = None,
        info: dict[str, np.ndarray] | None = None,
    ) -> StepResult:
        """The `StepResult` of a control step that executed ``action`` (from `act`) and ended in this state."""
        self.last_action[:] = action
        state = self.state(qpos, qvel, object_angle, sites)
        terms = self.terms.rewards(state, action)
        return StepResult(
            observation=self.observe(state),
            reward=terms.sum(axis=1),
            reward_terms=terms,
            success_signal=self.terms.signal(state),
            info={
                "object_angle": state.object_angle.copy(),
                "object_opening": state.object_angle - self.initial,
                # for the per-rollout metrics (dexspec.core.metrics): joint speeds and the nearest joint limit
                "qpos": state.qpos,
                "qvel": state.qvel,
                "joint_limit_margin": joint_limit_margin(state.qpos, self.ctx.joint_range),
                **(info or {}),
            },
        )

    def episode_success(self, success_signals: np.ndarray) -> np.ndarray:
        return self.terms.episode_success(success_signals)

    def set_noise(self, observation: float, action: float) -> None:
        self.obs_noise, self.act_noise = self.terms.check_noise(observation, action)
