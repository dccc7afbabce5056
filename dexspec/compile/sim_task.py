"""``SimVectorTask``: N MuJoCo simulations of one compiled spec in lock-step, over ``mujoco.batch.Batch``.

The hot loop is numpy over N: map actions to controls, write the bound ``ctrl`` rows, ``Batch.step(nstep=
frame_skip)`` on the batch's threads, read the bound ``qpos``/``qvel`` rows and evaluate the registered terms on
them. No per-environment Python, no dm_control observables. A reset rewrites state rows (mj_resetData-cheap, no
recompile), redraws the object's initial angle and, if the spec randomizes physics, the per-environment model
parameters (``randomize.py``).
"""

from __future__ import annotations

import numpy as np

from dexspec.compile.model import ModelInfo, build, compile_model, joint_dof_index, joint_qpos_index, task_core
from dexspec.compile.randomize import Randomizer
from dexspec.core.actions import PD_MODES, ProfileVelocity, configure_actuators
from dexspec.core.resources import available_cores
from dexspec.core.task import StepResult


class SimVectorTask:
    """The batched simulated task (implements ``dexspec.core.task.VectorTask``)."""

    reset_duration = 0.0

    def __init__(self, spec, num_envs: int, num_threads: int | None = None, info: ModelInfo | None = None):
        import mujoco
        import mujoco.batch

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
        self.obj_qpos = int(joint_qpos_index(m, (self.info.object_joint,))[0])
        self.mode = spec.action.mode
        configure_actuators(
            m, self.act_ids, self.mode, parts.ctrl_range, parts.kp, parts.kd, parts.max_torque, parts.no_load_speed
        )
        # the servos' set points ramp at their profile velocity on every physics step (PD modes of robots with one)
        self.profile = ProfileVelocity(parts.profile_velocity, self.info.timestep, num_envs)
        self._ramp = self.mode in PD_MODES and self.profile.active
        self._ctrl_spec = int(mujoco.mjtState.mjSTATE_CTRL)
        self.core = task_core(spec, self.info, num_envs)
        # Threads: the caller's, else the spec's sim.threads, else every core this process may run on. Each env is
        # stepped by one thread alone, so the count changes speed, never results.
        self.num_threads = num_threads or spec.sim.threads or available_cores()
        self.batch: mujoco.batch.Batch = mujoco.batch.Batch(m, num_envs, self.num_threads)  # None once closed
        self._qpos, self._qvel, self._ctrl = self.batch.bind("qpos"), self.batch.bind("qvel"), self.batch.bind("ctrl")
        self.randomizer = Randomizer(spec, m, self.batch, self.act_ids, self.mode in PD_MODES)
        roles = self.core.terms.require_sites(self.info.sites)
        self._site_ids = {r: m.site(self.info.sites[r]).id for r in roles}
        self._site_xpos = self.batch.bind("site_xpos") if roles else None
        self._stage = mujoco.mjtStage.mjSTAGE_POS if roles else mujoco.mjtStage.mjSTAGE_NONE
        self.observation_names = self.core.observation_names
        self.observation_size = self.core.observation_size
        self.reward_term_names = self.core.reward_term_names
        self.action_size = self.core.action_size
        self._record_substeps = False
        # The integration state row of a freshly reset simulation in the default pose: a reset copies it into
        # every row (time, qpos, qvel, warm start, ctrl, applied forces), as cheap as a numpy copy.
        self._state_rows = self.batch.state
        self.batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._qpos[0, self.qpos_idx] = parts.default_qpos
        self._state0 = self._state_rows[0].copy()

    # ------------------------------------------------------------ protocol

    def reset(self, seed: int, init_angle: float | np.ndarray | None = None) -> np.ndarray:
        randomize = self.randomizer.apply if self.randomizer.active else None
        angle = self.core.begin_episode(seed, init_angle, randomize)
        self._state_rows[:] = self._state0
        self._qpos[:, self.obj_qpos] = angle
        self._ctrl[:] = 0.0
        self._ctrl[:, self.act_ids] = self.core.start_controls(self._qpos[:, self.qpos_idx])
        self.profile.reset(self._ctrl[:, self.act_ids])
        if self._stage != 0:
            self.batch.forward(stage=self._stage)
        return self.core.observe(self.core.state(*self._readings()))

    def step(self, action: np.ndarray) -> StepResult:
        a, controls = self.core.act(action)
        info: dict[str, np.ndarray] = {}
        if self._ramp:
            # every physics step's set point in one batched call (no Python per substep)
            ctrl = np.repeat(self._ctrl[:, None, :], self.frame_skip, axis=1)
            ctrl[:, :, self.act_ids] = self.profile.substeps(controls, self.frame_skip)
            trace = self.batch.rollout(self.frame_skip, control=ctrl, control_spec=self._ctrl_spec, record=("qpos",))[
                "qpos"
            ]
            if self._stage != 0:
                self.batch.forward(stage=self._stage)
            if self._record_substeps:
                info["joint_angles_substeps"] = trace[:, :, self.qpos_idx]
            return self.core.finish_step(a, *self._readings(), info=info)
        self._ctrl[:, self.act_ids] = controls
        if self._record_substeps and self._stage == 0:
            # the same substeps as Batch.step, with the joint angles after each (for vibration analysis)
            trace = self.batch.rollout(self.frame_skip, record=("qpos",))["qpos"]
            info["joint_angles_substeps"] = trace[:, :, self.qpos_idx]
        else:
            self.batch.step(nstep=self.frame_skip, stage=self._stage)
        return self.core.finish_step(a, *self._readings(), info=info)

    def episode_success(self, success_signals: np.ndarray) -> np.ndarray:
        return self.core.episode_success(success_signals)

    def set_noise(self, observation: float, action: float) -> None:
        self.core.set_noise(observation, action)

    def set_substep_recording(self, enabled: bool) -> None:
        """Also report the joint angles after every physics step: ``info["joint_angles_substeps"]``, shaped
        (N, frame_skip, n_joints). The paper's smoothness argument is about motion inside a control period, which
        the control-rate observation cannot show. Tasks whose terms need site kinematics (the door) do not
        support it."""
        if enabled and self._stage != 0:
            raise ValueError(f"spec '{self.spec.name}': substep recording is not available for tasks with site terms")
        self._record_substeps = bool(enabled)

    def close(self) -> None:
        self.batch = None  # type: ignore[assignment]

    def state(self):
        """The `BatchState` the terms read now (a copy): for tests and tools that look inside an episode."""
        return self.core.state(*self._readings())

    # ------------------------------------------------------------ helpers

    def _readings(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """(qpos, qvel, object angle, sites) of every simulation: the physical state the core's terms read."""
        sites = {}
        if self._site_xpos is not None:
            sites = {r: self._site_xpos[:, i] for r, i in self._site_ids.items()}
        return self._qpos[:, self.qpos_idx], self._qvel[:, self.dof_idx], self._qpos[:, self.obj_qpos], sites

    @property
    def warnings(self) -> int:
        """Total MuJoCo warning count over all simulations since the batch was made."""
        return int(np.asarray(self.batch.warning).sum())

    @property
    def physics_parameters(self) -> dict[str, np.ndarray]:
        """The randomization multipliers drawn at the last reset, (N,) each."""
        return dict(self.randomizer.last)
