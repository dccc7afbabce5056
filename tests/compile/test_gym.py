"""The gymnasium adapter: passes gymnasium's checker, truncates at the horizon, reports terms and success."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from conftest import REPO, SPECS, load
from gymnasium.utils.env_checker import check_env

from dexspec.compile import gym_env
from dexspec.compile.sim_task import SimVectorTask
from dexspec.demos.scripted import make_scripted_controller
from dexspec.schema.errors import SpecError


@pytest.mark.slow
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


def test_a_closed_env_says_so_on_reset_and_step():
    env = gym_env(load("valve_dapg_wide.yaml"))
    env.reset(seed=0)
    env.close()
    for use in (lambda: env.reset(seed=0), lambda: env.step(np.zeros(env.action_space.shape))):
        with pytest.raises(RuntimeError, match="gym environment is closed; make a new one"):
            use()


@pytest.mark.slow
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


SPEC_PATH = str(SPECS / "valve_npg.yaml")


@pytest.mark.slow
def test_gymnasium_make_takes_a_spec_path_and_overrides_and_passes_the_checker():
    import dexspec.compile

    env = gym.make(dexspec.compile.ENV_ID, spec=SPEC_PATH, overrides=["reward=r1", "algorithm.horizon=12"])
    assert env.unwrapped.spec_.algorithm.horizon == 12 and list(env.unwrapped.spec_.reward) == ["angle_error"]
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum).*")
        check_env(env.unwrapped, skip_render_check=True)
    env.close()
    env.close()  # gymnasium's wrappers and checker close more than once
    # the module:id form imports dexspec.compile itself
    assert gym.make("dexspec.compile:dexspec/Spec-v0", spec=SPEC_PATH).unwrapped.horizon == 40


def test_gym_env_takes_a_path_even_after_its_module_is_imported():
    import dexspec.compile.gym_env  # noqa: F401 - binds the submodule over the package's function name
    from dexspec.compile import gym_env as by_name

    env = by_name(SPEC_PATH, ["seed=3"])
    assert env.spec_.seed == 3 and env.reset(seed=0)[0].shape == env.observation_space.shape
    with pytest.raises(SpecError, match="did you mean 'step_size'"):
        by_name(SPEC_PATH, ["algorithm.stepsize=0.1"])


def test_vector_env_is_the_batched_task_with_auto_reset_at_the_horizon():
    from gymnasium.vector import VectorEnv

    spec = load("valve_npg.yaml", "algorithm.horizon=5")
    env = gym.make_vec("dexspec/Spec-v0", num_envs=3, spec=SPEC_PATH, overrides=["algorithm.horizon=5"])
    assert isinstance(env.unwrapped, VectorEnv) and env.num_envs == 3
    assert env.single_action_space.shape == (env.unwrapped.task.action_size,)
    task = SimVectorTask(spec, 3)
    obs, _ = env.reset(seed=7)
    np.testing.assert_allclose(obs, task.reset(7), atol=1e-12)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(5, 3, task.action_size))
    signals = []
    for t in range(5):
        obs, reward, terminated, truncated, info = env.step(actions[t])
        expected = task.step(actions[t])
        signals.append(expected.success_signal)
        np.testing.assert_allclose(obs, expected.observation, atol=1e-12)
        np.testing.assert_allclose(reward, expected.reward, atol=1e-12)
        assert not terminated.any() and truncated.tolist() == [t == 4] * 3
    np.testing.assert_array_equal(info["success"], task.episode_success(np.array(signals)))
    # NEXT_STEP (gymnasium's default): the next step starts new episodes and ignores its action
    obs, reward, _, truncated, _ = env.step(actions[0])
    assert reward.tolist() == [0.0] * 3 and not truncated.any()
    assert env.observation_space.contains(obs)
    env.close()


def test_vector_env_same_step_mode_returns_the_final_observation_in_info():
    from dexspec.compile import gym_vector_env

    env = gym_vector_env(SPEC_PATH, 2, ["algorithm.horizon=3"], autoreset_mode="SameStep")
    first, _ = env.reset(seed=1)
    for _ in range(3):
        obs, _, _, truncated, info = env.step(np.zeros((2, env.unwrapped.task.action_size)))
    assert truncated.all() and info["_final_obs"].all()
    assert not np.allclose(info["final_obs"], obs)  # obs is already the next episode's first observation
    assert obs.shape == first.shape and env.metadata["autoreset_mode"].value == "SameStep"
    env.close()


def test_vector_env_bench_reports_a_ratio():
    """The speed target (>= 0.8x of the batched task) is a benchmark figure, bench/bench_gym_vector.py; here only
    that it runs and reports a ratio (timings on a shared machine are not a test)."""
    import importlib.util

    path = REPO / "bench" / "bench_gym_vector.py"
    module_spec = importlib.util.spec_from_file_location("bench_gym_vector", path)
    bench = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(bench)
    result = bench.measure(load("valve_npg.yaml", "algorithm.horizon=4"), envs=4, episodes=2, repeats=1)
    assert result["ratio"] > 0 and result["task_steps_per_s"] > 0


@pytest.mark.slow
def test_stable_baselines3_example_trains_on_the_vector_env_and_evaluates(capsys):
    """docs/examples/sb3_train.py at a tiny budget: SB3's PPO on DexspecVectorEnv, then dexspec's evaluation."""
    import importlib.util
    import json

    if importlib.util.find_spec("stable_baselines3") is None:
        pytest.skip("stable-baselines3 is an optional extra: pip install -e '.[sb3]'")
    path = REPO / "docs" / "examples" / "sb3_train.py"
    module_spec = importlib.util.spec_from_file_location("sb3_train", path)
    example = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(example)
    argv = [SPEC_PATH, "--steps", "128", "--envs", "4", "algorithm.horizon=16", "evaluation.rollouts=3"]
    assert example.main(argv) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["algorithm"] == "PPO" and result["env_steps"] >= 128 and result["rollouts"] == 3
    assert 0.0 <= result["success_rate"] <= 1.0 and result["trained"] is (result["success_rate"] == 1.0)
