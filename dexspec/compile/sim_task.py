"""``SimVectorTask``: N MuJoCo simulations of one compiled spec in lock-step, over ``mujoco.batch.Batch``.

The hot loop is numpy over N: map actions to controls, write the bound ``ctrl`` rows, ``Batch.step(nstep=
frame_skip)`` on the batch's threads, read the bound ``qpos``/``qvel`` rows and evaluate the registered terms on
them. No per-environment Python, no dm_control observables. A reset rewrites state rows (mj_resetData-cheap, no
recompile), redraws the object's initial angle and, if the spec randomizes physics, the per-environment model
parameters (``randomize.py``).
"""

from __future__ import annotations

import numpy as np

from dexspec.compile.model import ModelInfo, build, compile_model, joint_dof_index, joint_qpos_index
from dexspec.compile.randomize import Randomizer
from dexspec.core.actions import PD_MODES, ActionMapper, configure_actuators
from dexspec.core.task import StepResult
from dexspec.core.terms import BatchState, TermContext
from dexspec.core.terms.wiring import SpecTerms
from dexspec.schema.catalog import ROBOTS
from dexspec.schema.sizes import observed_terms


def observation_term_names(spec) -> list[str]:
    """The observed terms in order (the schema's definition, ``sizes.observed_terms``: sim2real C appends
    ``last_action``)."""
    return observed_terms(spec)


class SimVectorTask:
    """The batched simulated task (implements ``dexspec.core.task.VectorTask``)."""

    reset_duration = 0.0

    def __init__(self, spec, num_envs: int, num_threads: int = 2, info: ModelInfo | None = None):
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
        configure_actuators(m, self.act_ids, self.mode, parts.ctrl_range, parts.kp, parts.kd, parts.max_torque)
        self.mapper = ActionMapper(
            self.mode,
            spec.action.scale,
            self.control_period,
            parts.ctrl_range,
            parts.max_velocity,
            parts.max_torque,
            num_envs,
        )
        self.batch = mujoco.batch.Batch(m, num_envs, num_threads)
        self._qpos, self._qvel, self._ctrl = self.batch.bind("qpos"), self.batch.bind("qvel"), self.batch.bind("ctrl")
        self._time = self.batch.bind("time")
        self.randomizer = Randomizer(spec, m, self.batch, self.act_ids, self.mode in PD_MODES)

        catalog_joints = {j.name: (j.low, j.high) for j in ROBOTS[spec.robot.type].joints}
        self.ctx = TermContext(
            joint_names=parts.joint_names,
            joint_range=np.array(
                [catalog_joints.get(j, tuple(r)) for j, r in zip(parts.joint_names, parts.ctrl_range, strict=True)]
            ),
            max_velocity=parts.max_velocity,
            object_angle_range=self.info.object.angle_range,
            goal=float(spec.goal.angle),
        )
        self.terms = SpecTerms(spec, self.ctx)
        self.obs_terms = self.terms.observation_terms
        self.reward_term_names = self.terms.reward_names
        roles = self.terms.require_sites(self.info.sites)
        self._site_ids = {r: m.site(self.info.sites[r]).id for r in roles}
        self._site_xpos = self.batch.bind("site_xpos") if roles else None
        self._stage = mujoco.mjtStage.mjSTAGE_POS if roles else mujoco.mjtStage.mjSTAGE_NONE
        self.observation_names = self.terms.observation_names
        self.observation_size = self.terms.observation_size
        self.action_size = len(parts.joint_names)
        self.obs_noise, self.act_noise = spec.observation.noise, spec.action.noise
        self._rng = np.random.default_rng(spec.seed)
        self._last_action = np.zeros((num_envs, self.action_size))
        self._record_substeps = False
        self._initial = np.zeros(num_envs)
        # The integration state row of a freshly reset simulation in the default pose: a reset copies it into
        # every row (time, qpos, qvel, warm start, ctrl, applied forces), as cheap as a numpy copy.
        self._state_rows = self.batch.state
        self.batch.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._qpos[0, self.qpos_idx] = parts.default_qpos
        self._state0 = self._state_rows[0].copy()

    # ------------------------------------------------------------ protocol

    def reset(self, seed: int, init_angle: float | None = None) -> np.ndarray:
        import mujoco

        self._rng = np.random.default_rng(seed)
        n = self.num_envs
        if self.randomizer.active:
            self.randomizer.apply(self._rng)
        lo, hi = self.spec.object.initial_angle.low, self.spec.object.initial_angle.high
        angle = np.full(n, float(init_angle)) if init_angle is not None else self._rng.uniform(lo, hi, size=n)
        self._state_rows[:] = self._state0
        self._qpos[:, self.obj_qpos] = angle
        self._initial = angle.copy()
        self._ctrl[:] = 0.0
        self._ctrl[:, self.act_ids] = self.mapper.reset(self._qpos[:, self.qpos_idx])
        self._last_action[:] = 0.0
        if self._stage != mujoco.mjtStage.mjSTAGE_NONE:
            self.batch.forward(stage=self._stage)
        return self._observe(self._state())

    def step(self, action: np.ndarray) -> StepResult:
        a = np.clip(np.asarray(action, dtype=float).reshape(self.num_envs, self.action_size), -1.0, 1.0)
        applied = a
        if self.act_noise > 0:
            applied = np.clip(a + self._rng.uniform(-2 * self.act_noise, 2 * self.act_noise, size=a.shape), -1, 1)
        self._ctrl[:, self.act_ids] = self.mapper(applied)
        info: dict[str, np.ndarray] = {}
        if self._record_substeps and self._stage == 0:
            # the same substeps as Batch.step, with the joint angles after each (for vibration analysis)
            trace = self.batch.rollout(self.frame_skip, record=("qpos",))["qpos"]
            info["joint_angles_substeps"] = trace[:, :, self.qpos_idx]
        else:
            self.batch.step(nstep=self.frame_skip, stage=self._stage)
        self._last_action[:] = a
        state = self._state()
        terms = self.terms.rewards(state, a)
        return StepResult(
            observation=self._observe(state),
            reward=terms.sum(axis=1),
            reward_terms=terms,
            success_signal=self.terms.signal(state),
            info={
                "object_angle": state.object_angle.copy(),
                "object_opening": state.object_angle - self._initial,
                **info,
            },
        )

    def episode_success(self, success_signals: np.ndarray) -> np.ndarray:
        return self.terms.episode_success(success_signals)

    def set_noise(self, observation: float, action: float) -> None:
        self.obs_noise, self.act_noise = self.terms.check_noise(observation, action)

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

    # ------------------------------------------------------------ helpers

    def _state(self) -> BatchState:
        sites = {}
        if self._site_xpos is not None:
            sites = {r: self._site_xpos[:, i].copy() for r, i in self._site_ids.items()}
        return BatchState(
            qpos=self._qpos[:, self.qpos_idx],
            qvel=self._qvel[:, self.dof_idx],
            object_angle=self._qpos[:, self.obj_qpos].copy(),
            object_initial=self._initial,
            goal=self.ctx.goal,
            last_action=self._last_action.copy(),
            sites=sites,
        )

    def _observe(self, state: BatchState) -> np.ndarray:
        return self.terms.observe(state, self.obs_noise, self._rng)

    @property
    def warnings(self) -> int:
        """Total MuJoCo warning count over all simulations since the batch was made."""
        return int(np.asarray(self.batch.warning).sum())

    @property
    def physics_parameters(self) -> dict[str, np.ndarray]:
        """The randomization multipliers drawn at the last reset, (N,) each."""
        return dict(self.randomizer.last)
