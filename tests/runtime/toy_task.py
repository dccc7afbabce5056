"""A tiny numpy VectorTask for algorithm tests: drive a 2-D point to a goal. No simulator involved."""

from __future__ import annotations

import numpy as np

from dexspec.core.task import StepResult


class PointReachTask:
    """x_{t+1} = x_t + 0.2 a_t; reward = -|x - goal|; success if within 0.2 of the goal for 20% of steps."""

    observation_names = ("x0", "x1", "g0", "g1")
    reward_term_names = ("distance",)

    def __init__(self, num_envs: int = 16):
        self.num_envs = num_envs
        self.observation_size = 4
        self.action_size = 2
        self.control_period = 0.1
        self.reset_duration = 0.0
        self.goal = np.array([0.8, -0.5])
        self.x = np.zeros((num_envs, 2))

    def _obs(self) -> np.ndarray:
        return np.concatenate([self.x, np.broadcast_to(self.goal, self.x.shape)], axis=1)

    def reset(self, seed: int, init_angle: float | None = None) -> np.ndarray:
        rng = np.random.default_rng(seed)
        self.x = rng.uniform(-0.1, 0.1, size=(self.num_envs, 2))
        return self._obs()

    def step(self, action: np.ndarray) -> StepResult:
        self.x = self.x + 0.2 * np.clip(action, -1, 1)
        distance = np.linalg.norm(self.x - self.goal, axis=1)
        return StepResult(self._obs(), -distance, -distance[:, None], distance)

    def episode_success(self, success_signals: np.ndarray) -> np.ndarray:
        return (success_signals < 0.2).mean(axis=0) >= 0.2

    def set_noise(self, observation: float, action: float) -> None:
        pass

    def close(self) -> None:
        pass
