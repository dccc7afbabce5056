"""Term registries against the catalogue, the paper's valve reward, and the success criteria."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import load

from dexspec.core.terms import OBSERVATION_TERMS, REWARD_TERMS, SUCCESS_SIGNALS, episode_success
from dexspec.schema import catalog


def test_registries_match_the_catalogue_exactly():
    assert set(OBSERVATION_TERMS) == set(catalog.OBSERVATION_TERMS)
    assert set(REWARD_TERMS) == set(catalog.REWARD_TERMS)
    assert set(SUCCESS_SIGNALS) == set(catalog.SUCCESS_SIGNALS)


def _paper_valve_reward(theta: np.ndarray, goal: float) -> np.ndarray:
    """r = -|d| + 10 * 1{|d| < 0.1} + 50 * 1{|d| < 0.05}, written out from the paper."""
    d = np.abs(theta - goal)
    return -d + 10.0 * (d < 0.1) + 50.0 * (d < 0.05)


def test_valve_reward_is_the_paper_formula_of_the_object_angle():
    from dexspec.compile.sim_task import SimVectorTask

    spec = load("valve_npg.yaml")
    task = SimVectorTask(spec, 6)
    goal = spec.goal.angle
    # initial angles around the goal, inside and outside both bonus bands
    for angle in (goal - 0.2, goal - 0.07, goal - 0.03, goal + 0.02, goal + 0.08, 0.0):
        task.reset(0, init_angle=angle)
        result = task.step(np.zeros((6, task.action_size)))
        theta = result.info["object_angle"]
        np.testing.assert_allclose(result.reward, _paper_valve_reward(theta, goal), atol=1e-12)
        np.testing.assert_allclose(result.reward_terms.sum(axis=1), result.reward)
        assert task.reward_term_names == ("angle_error", "near_bonus", "close_bonus")
        np.testing.assert_allclose(result.success_signal, np.abs(theta - goal))


def test_r3_control_cost_is_the_joint_speed_norm():
    from dexspec.compile.sim_task import SimVectorTask

    spec = load("valve_npg.yaml", "reward=r3")
    task = SimVectorTask(spec, 3)
    task.reset(0)
    result = task.step(np.random.default_rng(0).uniform(-1, 1, (3, task.action_size)))
    qdot = task._qvel[:, task.dof_idx]
    np.testing.assert_allclose(result.reward_terms[:, 3], -np.linalg.norm(qdot, axis=1))
    assert np.all(result.reward_terms[:, 3] < 0)  # the random action moved the fingers


def test_fraction_below_counts_the_share_of_steps_under_the_threshold():
    thr = math.radians(20)
    t = 10
    signals = np.full((t, 3), 1.0)
    signals[8:, 0] = 0.1  # 2 of 10 steps below: exactly 20 %
    signals[9:, 1] = 0.1  # 1 of 10 steps: 10 %
    signals[:, 2] = thr  # equal to the threshold is not below
    assert episode_success(signals, "fraction_below", thr, 0.2).tolist() == [True, False, False]


def test_any_above_needs_one_step_over_the_threshold():
    thr = math.radians(30)
    signals = np.zeros((5, 2))
    signals[3, 0] = thr + 1e-3
    signals[:, 1] = thr
    assert episode_success(signals, "any_above", thr, 0.0).tolist() == [True, False]


def test_unknown_criterion_is_an_error():
    with pytest.raises(ValueError, match="unknown success criterion"):
        episode_success(np.zeros((2, 1)), "most", 0.1, 0.2)


def test_joint_speed_penalty_counts_only_speed_above_the_limit():
    from dexspec.core.terms import BatchState

    qvel = np.array([[0.5, -3.0, 2.5], [0.0, 0.0, 0.0]])
    state = BatchState(
        qpos=np.zeros((2, 3)),
        qvel=qvel,
        object_angle=np.zeros(2),
        object_initial=np.zeros(2),
        goal=0.0,
        last_action=np.zeros((2, 3)),
    )
    cost = REWARD_TERMS["joint_speed_penalty"](state, np.zeros((2, 3)), {"limit": 2.0})
    np.testing.assert_allclose(cost, [1.0 + 0.5, 0.0])


@pytest.mark.slow
def test_a_spec_override_trains_with_the_joint_speed_penalty(tmp_path):
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train

    spec = load(
        "valve_npg.yaml",
        "+reward.speed_cost={term:joint_speed_penalty,weight:-0.1,params:{limit:2.0}}",
        "algorithm.iterations=1",
        "algorithm.trajectories_per_iter=4",
        "algorithm.horizon=8",
        "evaluation.rollouts=2",
    )
    summary = train(spec, tmp_path / "run", make_task, quiet=True)
    assert "speed_cost" in summary["reward_terms"]
    header = (tmp_path / "run" / "metrics.csv").read_text().splitlines()[0]
    assert "reward.speed_cost" in header
