"""What every batched simulation engine of a compiled spec shares: ``BatchedTask``, the ``VectorTask`` protocol on
top of a handful of engine hooks.

Two engines step the same compiled ``MjModel``: the C engine (``sim_task.SimVectorTask`` over ``mujoco.batch``) and
MuJoCo Warp (``warp_task.WarpVectorTask``). Everything a spec says about a task beyond "advance the physics" lives
here once (the model, the actuator configuration, the profile-velocity set-point ramp, the task core and the order
of a reset and a step), so that the two engines cannot drift apart; a subclass only moves state in and out of its
engine:

- ``_restore(angle)``: every env back to the start state of the default pose, the object at ``angle`` (N,)
- ``_set_controls(controls)``: zero every actuator's control, then the robot's actuators' (N, n)
- ``_advance(controls, record)``: ``frame_skip`` physics steps; ``controls`` is (N, n) held for all of them, or
  (N, frame_skip, n) one set point per physics step (the ramp); site positions are up to date afterwards; returns
  the (N, frame_skip, nq) qpos after each step when ``record``, else None
- ``_forward()``: site positions of the current state
- ``_readings()``: (qpos, qvel, object angle, sites) of the robot's joints, as the terms read them
"""

from __future__ import annotations

import numpy as np

from dexspec.compile.model import (
    ModelInfo,
    build,
    compile_model,
    joint_dof_index,
    joint_qpos_index,
    object_qpos_index,
    task_core,
)
from dexspec.core.actions import PD_MODES, ProfileVelocity, configure_actuators
from dexspec.core.task import StepResult


class BatchedTask:
    """The engine-independent half of a batched simulated task (see the module docstring)."""

    reset_duration = 0.0

    def __init__(self, spec, num_envs: int, info: ModelInfo | None = None):
        if num_envs < 1:
            raise ValueError(f"num_envs must be at least 1, got {num_envs}")
        self.spec = spec
        self.info = info or build(spec)
        self.model = compile_model(self.info)
        m = self.model
        self.num_envs = num_envs
        self.frame_skip = self.info.frame_skip
        self.control_period = self.info.timestep * self.frame_skip
        parts = self.info.robot
        self.act_ids = np.array([m.actuator(a).id for a in self.info.actuator_names], dtype=int)
        self.qpos_idx = joint_qpos_index(m, self.info.joint_names)
        self.dof_idx = joint_dof_index(m, self.info.joint_names)
        self.obj_qpos = object_qpos_index(m, self.info.object_joint)  # (7,) pose addresses for a free object
        self.mode = spec.action.mode
        configure_actuators(
            m, self.act_ids, self.mode, parts.ctrl_range, parts.kp, parts.kd, parts.max_torque, parts.no_load_speed
        )
        # the servos' set points ramp at their profile velocity on every physics step (PD modes of robots with one)
        assert parts.profile_velocity is not None  # RobotParts makes None (no profile) an array of inf
        self.profile = ProfileVelocity(parts.profile_velocity, self.info.timestep, num_envs)
        self._ramp = self.mode in PD_MODES and self.profile.active
        self._anchor = self._ramp and spec.robot.anchors_goals_to_measured
        self.core = task_core(spec, self.info, num_envs)
        roles = self.core.terms.require_sites(self.info.sites)
        self._site_ids = {r: m.site(self.info.sites[r]).id for r in roles}
        self.observation_names = self.core.observation_names
        self.observation_size = self.core.observation_size
        self.reward_term_names = self.core.reward_term_names
        self.action_size = self.core.action_size
        self._record_substeps = False
        self.randomizer = None  # set by the engine: a Randomizer over its per-env model fields

    @property
    def _has_sites(self) -> bool:
        return bool(self._site_ids)

    # ------------------------------------------------------------ protocol

    def reset(self, seed: int, init_angle: float | np.ndarray | None = None) -> np.ndarray:
        randomize = self._randomize if self.randomizer is not None and self.randomizer.active else None
        angle = self.core.begin_episode(seed, init_angle, randomize)
        self._restore(angle)
        controls = self.core.start_controls(self._readings()[0])
        self._set_controls(controls)
        self.profile.reset(controls)
        if self._has_sites:
            self._forward()
        return self.core.observe(self.core.state(*self._readings()))

    def step(self, action: np.ndarray) -> StepResult:
        a, controls = self.core.act(action)
        if self._anchor:  # ROBEL's D'Claw: goals within one control step of the measured angles
            controls = self.profile.anchor(controls, self._readings()[0], self.control_period)
        if self._ramp:
            # every physics step's set point at once (no Python per substep in the C engine)
            controls = self.profile.substeps(controls, self.frame_skip)
        trace = self._advance(controls, self._record_substeps)
        info = {"joint_angles_substeps": trace[:, :, self.qpos_idx]} if trace is not None else {}
        return self.core.finish_step(a, *self._readings(), info=info)

    def episode_success(self, success_signals: np.ndarray) -> np.ndarray:
        return self.core.episode_success(success_signals)

    def set_noise(self, observation: float, action: float) -> None:
        self.core.set_noise(observation, action)

    def set_substep_recording(self, enabled: bool) -> None:
        """Also report the joint angles after every physics step: ``info["joint_angles_substeps"]``, shaped
        (N, frame_skip, n_joints). The paper's smoothness argument is about motion inside a control period, which
        the control-rate observation cannot show. Tasks whose terms need site kinematics (``TermFacts.sites``) do not
        support it."""
        if enabled and self._has_sites:
            raise ValueError(f"spec '{self.spec.name}': substep recording is not available for tasks with site terms")
        self._record_substeps = bool(enabled)

    def state(self):
        """The `BatchState` the terms read now (a copy): for tests and tools that look inside an episode."""
        return self.core.state(*self._readings())

    @property
    def physics_parameters(self) -> dict[str, np.ndarray]:
        """The randomization multipliers drawn at the last reset, (N,) each."""
        return dict(self.randomizer.last) if self.randomizer is not None else {}

    # ------------------------------------------------------------ engine hooks

    def _randomize(self, rng: np.random.Generator) -> None:
        """Draw this reset's physics parameters into the engine's per-env model fields."""
        assert self.randomizer is not None
        self.randomizer.apply(rng)

    def _restore(self, angle: np.ndarray) -> None:
        raise NotImplementedError

    def _set_controls(self, controls: np.ndarray) -> None:
        raise NotImplementedError

    def _advance(self, controls: np.ndarray, record: bool) -> np.ndarray | None:
        raise NotImplementedError

    def _forward(self) -> None:
        raise NotImplementedError

    def _readings(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        raise NotImplementedError
