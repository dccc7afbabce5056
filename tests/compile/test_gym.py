"""The gymnasium adapter: passes gymnasium's checker, truncates at the horizon, reports terms and success."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import load
from gymnasium.utils.env_checker import check_env

from dexspec.compile import gym_env
from dexspec.compile.sim_task import SimVectorTask
from dexspec.demos.scripted import make_scripted_controller


@pytest.mark.parametrize("name", ["valve_npg.yaml", "door_npg.yaml"])
def test_gymnasium_env_checker_passes(name):
    env = gym_env(load(name))
    assert isinstance(env, gym.Env)
    with warnings.catch_warnings():
        # Unbounded observation Boxes (joint velocities, angles that wind up) are deliberate.
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum).*")
        check_env(env, skip_render_check=True)
    assert env.action_space.shape == (env.task.action_size,)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)


def test_reset_with_a_seed_matches_the_batched_task():
    spec = load("valve_dapg_wide.yaml")
    env = gym_env(spec)
    task = SimVectorTask(spec, 1)
    for seed in (0, 11):
        obs, info = env.reset(seed=seed)
        np.testing.assert_allclose(obs, task.reset(seed)[0], atol=1e-12)
        assert env.observation_space.contains(obs)


def test_truncated_at_the_horizon_with_success_and_reward_terms():
    spec = load("door_npg.yaml")
    env = gym_env(spec)
    controller = make_scripted_controller(spec)
    controller.reset(0)
    obs, _ = env.reset(seed=0)
    total, steps = 0.0, 0
    while True:
        action = controller.act(obs[None], steps)[0]
        obs, reward, terminated, truncated, info = env.step(action)
        steps += 1
        total += reward
        assert not terminated
        assert set(info["reward_terms"]) == set(spec.reward)
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
        if truncated:
            break
        assert "success" not in info
    assert steps == spec.algorithm.horizon
    assert info["success"] is True  # the scripted pull opens the door
    with pytest.raises(RuntimeError, match="reset"):
        env.step(env.action_space.sample())
    env.close()
