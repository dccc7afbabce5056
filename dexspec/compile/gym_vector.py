"""A ``gymnasium.vector.VectorEnv`` over the batched simulator, so vector-env trainers get its speed.

``DexspecVectorEnv(spec, num_envs)`` wraps one ``SimVectorTask`` (N MuJoCo simulations stepped in lock-step on
``mujoco.batch`` threads) instead of N single environments in N processes. The spaces and per-step values are those
of the single env (``gym_env.DexspecGymEnv``): normalized [-1, 1] actions, the flat observation vector, rewards as
the weighted sum of the reward terms, ``terminated`` always False and ``truncated`` at the spec's horizon.

Every episode of a task has the same fixed length, so all N environments truncate on the same step and are reset
together (``SimVectorTask.reset`` redraws all initial states at once). ``autoreset_mode`` is gymnasium's:
``NEXT_STEP`` (gymnasium's default: the step after the last one returns the first observation of the next episode,
reward 0, and ignores its action) or ``SAME_STEP`` (the last step already returns the next episode's first
observation; the last one is in ``info["final_obs"]``, as stable-baselines3's VecEnv and CleanRL-style loops expect).
At an episode's last step ``info`` holds ``success`` (N,) bools, the spec's criterion over the episode; every step
holds ``reward_terms`` (N, n_terms), columns in ``reward_term_names``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space


class DexspecVectorEnv(VectorEnv):
    """N episodes of a spec as one gymnasium vector environment (see the module docstring)."""

    def __init__(
        self,
        spec,
        num_envs: int = 16,
        overrides: list[str] | tuple[str, ...] = (),
        num_threads: int = 2,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
    ):
        from dexspec.compile.gym_env import resolve_spec
        from dexspec.compile.sim_task import SimVectorTask

        self.spec_ = resolve_spec(spec, overrides)
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        if self.autoreset_mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode must be NEXT_STEP or SAME_STEP: episodes of a task end together")
        self.task = SimVectorTask(self.spec_, num_envs=num_envs, num_threads=num_threads)
        self.num_envs = num_envs
        self.horizon = self.spec_.algorithm.horizon
        self.reward_term_names = tuple(self.task.reward_term_names)
        self.metadata = {"autoreset_mode": self.autoreset_mode, "render_fps": int(round(self.spec_.robot.control_rate))}
        self.render_mode = None
        self.single_observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self.task.observation_size,), dtype=np.float64
        )
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self.task.action_size,), dtype=np.float64)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._signals = np.zeros((self.horizon, num_envs))
        self._t = 0
        self._pending_reset = False
        self._started = False
        self._init_angle: float | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """All N episodes; ``seed`` makes it ``SimVectorTask.reset(seed)`` (later auto-resets draw from it)."""
        super().reset(seed=seed)
        self._init_angle = (options or {}).get("init_angle")
        obs = self._start(seed)
        self._started = True
        return obs, {}

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        if self._pending_reset:  # NEXT_STEP: this step only starts the next episode
            obs = self._start(None)
            zeros = np.zeros(n, dtype=bool)
            return obs, np.zeros(n), zeros, zeros.copy(), {}
        result = self.task.step(actions)
        self._signals[self._t] = result.success_signal
        self._t += 1
        obs = result.observation
        done = self._t >= self.horizon
        truncated = np.full(n, done)
        infos: dict[str, Any] = {"reward_terms": result.reward_terms}
        if done:
            infos["success"] = np.asarray(self.task.episode_success(self._signals), dtype=bool)
            infos["_success"] = np.ones(n, dtype=bool)
            if self.autoreset_mode == AutoresetMode.SAME_STEP:
                infos["final_obs"], infos["_final_obs"] = obs, np.ones(n, dtype=bool)
                obs = self._start(None)
            else:
                self._pending_reset = True
        return obs, result.reward, np.zeros(n, dtype=bool), truncated, infos

    def close_extras(self, **kwargs: Any) -> None:
        self.task.close()

    def _start(self, seed: int | None) -> np.ndarray:
        if seed is None:
            seed = int(self.np_random.integers(2**31 - 1))
        self._t, self._pending_reset = 0, False
        return self.task.reset(int(seed), self._init_angle)


def gym_vector_env(spec, num_envs: int = 16, overrides=(), **kwargs: Any) -> DexspecVectorEnv:
    """The spec (a `Spec` or a spec file path plus overrides) as a batched ``gymnasium.vector.VectorEnv``."""
    return DexspecVectorEnv(spec, num_envs=num_envs, overrides=overrides, **kwargs)


def _make_vec(num_envs: int = 16, spec: str | Path | None = None, **kwargs: Any) -> DexspecVectorEnv:
    """``gymnasium.make_vec`` entry point (gymnasium passes ``num_envs`` first, the user's kwargs after)."""
    if spec is None:
        raise gym.error.Error(
            "dexspec/Spec-v0 needs spec=PATH (a spec file) or a Spec, e.g. spec='specs/valve_npg.yaml'"
        )
    kwargs.pop("render_mode", None)
    return DexspecVectorEnv(spec, num_envs=num_envs, **kwargs)
