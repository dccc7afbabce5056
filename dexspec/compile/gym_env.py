"""A gymnasium adapter over the composer environment, so other RL libraries can train on a dexspec task.

``gym_env(spec)`` wraps ``build_env(spec)``: Box spaces (the observation is the flat vector of the batched task, in
``observation_names`` order; actions are the normalized [-1, 1] commands), ``truncated`` at the spec's horizon
(the paper's episodes have a fixed length and no terminal states, so ``terminated`` is always False), and ``info``
with the weighted reward terms every step plus ``success`` (the spec's criterion over the episode) at its end.
``reset(seed=s)`` starts the episode exactly like ``SimVectorTask.reset(s)``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from dexspec.compile.composer_env import build_env


class DexspecGymEnv(gym.Env):
    """One environment of a spec, gymnasium API (``render_mode="rgb_array"`` renders the front camera)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, spec, render_mode: str | None = None, width: int = 320, height: int = 240):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.spec_ = spec
        self.env = build_env(spec)
        self.task = self.env.task
        self.horizon = spec.algorithm.horizon
        self.render_mode = render_mode
        self._size = (height, width)
        self._renderer = None
        self.metadata = {**self.metadata, "render_fps": int(round(spec.robot.control_rate))}
        ts = self.env.reset()
        size = self.task.observation_vector(ts.observation).shape[0]
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.task.action_size,), dtype=np.float64)
        self._t = 0
        self._started = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31 - 1))
        init_angle = (options or {}).get("init_angle")
        self.task.start_next_episode(int(seed), init_angle)
        ts = self.env.reset()
        self._t = 0
        self._started = True
        obs = self.task.observation_vector(ts.observation)
        return obs, {}

    def step(self, action):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        ts = self.env.step(np.asarray(action, dtype=np.float64))
        self._t += 1
        obs = self.task.observation_vector(ts.observation)
        truncated = self._t >= self.horizon
        info: dict[str, Any] = {
            "reward_terms": dict(zip(self.task.reward_term_names, self.task.reward_terms.tolist(), strict=True)),
            "success_signal": self.task.success_signals[-1],
        }
        if truncated:
            info["success"] = self.task.episode_success()
            self._started = False
        return obs, float(ts.reward), False, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        import mujoco

        from dexspec.compile.render import default_camera

        physics = self.env.physics
        if self._renderer is None:
            self._renderer = mujoco.Renderer(physics.model.ptr, *self._size)
        self._renderer.update_scene(physics.data.ptr, camera=default_camera(physics.model.ptr))
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self.env.close()


def gym_env(spec, render_mode: str | None = None) -> DexspecGymEnv:
    """The spec's task as a ``gymnasium.Env``."""
    return DexspecGymEnv(spec, render_mode=render_mode)
