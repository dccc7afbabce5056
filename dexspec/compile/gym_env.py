"""A gymnasium adapter over the composer environment, so other RL libraries can train on a dexspec task.

``gym_env(spec)`` wraps ``build_env(spec)``: Box spaces (the observation is the flat vector of the batched task, in
``observation_names`` order; actions are the normalized [-1, 1] commands), ``truncated`` at the spec's horizon
(the paper's episodes have a fixed length and no terminal states, so ``terminated`` is always False), and ``info``
with the weighted reward terms every step plus ``success`` (the spec's criterion over the episode) at its end.
``reset(seed=s)`` starts the episode exactly like ``SimVectorTask.reset(s)``.

``spec`` is a validated `Spec` or a spec file path plus ``overrides`` (as on the command line), so
``gymnasium.make("dexspec/Spec-v0", spec="specs/valve_npg.yaml", overrides=["reward=r1"])`` works once
``dexspec.compile`` is imported (it registers the id; ``gymnasium.make("dexspec.compile:dexspec/Spec-v0", ...)``
imports it for you). The batched counterpart is ``gym_vector.DexspecVectorEnv``.
"""

from __future__ import annotations

import dataclasses
import sys
import types
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

from dexspec.compile.composer_env import build_env

if TYPE_CHECKING:
    from dm_control import composer


def resolve_spec(spec, overrides: Sequence[str] = ()):
    """A `Spec` as is, or the spec file at ``spec`` loaded with ``overrides`` (SpecError lists its problems)."""
    from dexspec.schema.models import Spec

    if isinstance(spec, Spec):
        if overrides:
            raise TypeError("overrides apply to a spec file path; a Spec object is already resolved")
        return spec
    if isinstance(spec, str | Path):
        from dexspec.schema.loader import load_spec

        return load_spec(spec, list(overrides), require_demos=False)
    raise TypeError(f"spec must be a dexspec Spec or a spec file path, got {type(spec).__name__}")


class DexspecGymEnv(gym.Env):
    """One environment of a spec, gymnasium API (``render_mode="rgb_array"`` renders the front camera)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        spec,
        overrides: Sequence[str] = (),
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        spec = resolve_spec(spec, overrides)
        self.spec_ = spec
        self.env: composer.Environment | None = build_env(spec)  # None once closed
        self.task = self.env.task
        self.horizon = spec.algorithm.horizon
        self._env_spec: EnvSpec | None = None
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
        env = self._open_env()
        self.task.start_next_episode(int(seed), init_angle)
        ts = env.reset()
        self._t = 0
        self._started = True
        obs = self.task.observation_vector(ts.observation)
        return obs, {}

    def step(self, action):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        ts = self._open_env().step(np.asarray(action, dtype=np.float64))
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

    @property
    def spec(self) -> EnvSpec | None:
        """The registration ``gymnasium.make`` gave this env, with ``max_episode_steps`` the spec's horizon: the
        env truncates there itself (no TimeLimit needed), and libraries read the episode length from here."""
        return self._env_spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self._env_spec = None if value is None else dataclasses.replace(value, max_episode_steps=self.horizon)

    def render(self):
        if self.render_mode != "rgb_array":
            raise gym.error.Error(
                f"spec '{self.spec_.name}': render() needs render_mode='rgb_array' when the env is made "
                "(gymnasium.make(..., render_mode='rgb_array')); this env has render_mode=None"
            )
        import mujoco

        from dexspec.compile.render import default_camera

        physics = self._open_env().physics
        assert physics is not None, "the first reset (in __init__) compiled the physics"
        if self._renderer is None:
            self._renderer = mujoco.Renderer(physics.model.ptr, *self._size)
        self._renderer.update_scene(physics.data.ptr, camera=default_camera(physics.model.ptr))
        return self._renderer.render()

    def _open_env(self) -> composer.Environment:
        if self.env is None:
            raise RuntimeError(f"spec '{self.spec_.name}': this gym environment is closed; make a new one")
        return self.env

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self.env is not None:  # gymnasium calls close() more than once (wrappers, the env checker)
            self.env.close()
            self.env = None


def gym_env(spec, overrides: Sequence[str] = (), render_mode: str | None = None) -> DexspecGymEnv:
    """The spec's task (a `Spec`, or a spec file path plus overrides) as a ``gymnasium.Env``."""
    return DexspecGymEnv(spec, overrides, render_mode=render_mode)


def _make(spec: str | Path | None = None, **kwargs: Any) -> DexspecGymEnv:
    """``gymnasium.make`` entry point: the spec comes as a keyword."""
    if spec is None:
        raise gym.error.Error(
            "dexspec/Spec-v0 needs spec=PATH (a spec file) or a Spec, e.g. spec='specs/valve_npg.yaml'"
        )
    return DexspecGymEnv(spec, **kwargs)


class _CallableModule(types.ModuleType):
    """Python binds an imported submodule over the package attribute of the same name, so after this module is
    imported ``from dexspec.compile import gym_env`` yields the module, not the function; calling it still works."""

    def __call__(self, *args: Any, **kwargs: Any) -> DexspecGymEnv:
        return gym_env(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
