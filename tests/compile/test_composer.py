"""The composer environment is the batched task for one environment: same model, observations, rewards, success."""

from __future__ import annotations

import dm_env
import numpy as np
import pytest
from conftest import load
from dm_control import composer

from dexspec.compile import build_env
from dexspec.compile.composer_env import SpecTask
from dexspec.compile.model import build
from dexspec.compile.sim_task import SimVectorTask

CASES = [
    ("valve_npg.yaml",),
    ("door_npg.yaml",),
    ("allegro_valve_npg.yaml",),
    ("box_npg.yaml", "action=velocity"),
    ("valve_npg.yaml", "sim2real=C", "object.initial_angle=[-0.5,0.5]"),  # randomized physics and initial angle
    ("valve_npg.yaml", "+robot.goal_anchor=measured"),  # ROBEL's goal window, from the measured angles
]


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=lambda c: " ".join(c))
def test_same_observations_and_rewards_as_the_batched_task(case):
    spec = load(*case)
    seed = 7
    env = build_env(spec, seed=seed)
    assert isinstance(env, composer.Environment)
    task = env.task
    batched = SimVectorTask(spec, num_envs=1, num_threads=1)
    obs_b = batched.reset(seed)
    ts = env.reset()
    assert ts.step_type == dm_env.StepType.FIRST
    np.testing.assert_allclose(task.observation_vector(ts.observation), obs_b[0], rtol=1e-12, atol=1e-12)
    if batched.randomizer.active:
        m = env.physics.model.ptr
        ids = batched.act_ids
        np.testing.assert_allclose(m.actuator_gainprm[ids, 0], batched.batch.expand("actuator_gainprm")[0, ids, 0])
        assert not np.allclose(m.actuator_gainprm[ids, 0], batched.model.actuator_gainprm[ids, 0])
    rng = np.random.default_rng(0)
    signals_b, rewards_c, observations = [], [], []
    for _ in range(12):
        a = rng.uniform(-1, 1, size=batched.action_size)
        result = batched.step(a[None])
        ts = env.step(a)
        np.testing.assert_allclose(task.observation_vector(ts.observation), result.observation[0], atol=1e-9)
        assert ts.reward == pytest.approx(result.reward[0], abs=1e-9)
        np.testing.assert_allclose(task.reward_terms, result.reward_terms[0], atol=1e-9)
        assert task.success_signals[-1] == pytest.approx(result.success_signal[0], abs=1e-9)
        signals_b.append(result.success_signal)
        rewards_c.append(ts.reward)
        observations.append(result.observation[0])
    assert task.episode_success() == bool(batched.episode_success(np.array(signals_b))[0])
    # the actions did something: the joints moved (velocity mode at the speed limit may not reach the box in 12 steps)
    assert np.ptp(np.array(observations)[:, :9], axis=0).max() > 0.05


@pytest.mark.slow
def test_assembles_the_same_mjcf_as_the_batched_task():
    for name in ("valve_npg.yaml", "door_npg.yaml", "allegro_valve_npg.yaml", "foam_valve_npg.yaml"):
        spec = load(name)
        composer_xml = SpecTask(spec).root_entity.mjcf_model.to_xml_string()
        assert composer_xml == build(spec).root.to_xml_string(), name


def test_episode_lasts_the_horizon_and_ends_truncated():
    spec = load("valve_npg.yaml", "algorithm.horizon=7")
    env = build_env(spec)
    ts = env.reset()
    steps = 0
    while not ts.last():
        ts = env.step(np.zeros(env.action_spec().shape))
        steps += 1
    assert steps == 7
    assert ts.discount == 1.0  # a time limit, not a terminal state
    assert env.action_spec().shape == (9,)
    assert env.action_spec().minimum.min() == -1 and env.action_spec().maximum.max() == 1


@pytest.mark.slow
def test_resets_do_not_recompile_and_redraw_the_initial_angle():
    spec = load("valve_dapg_wide.yaml")
    env = build_env(spec)
    env.reset()
    model = env.physics.model.ptr
    angles = []
    for _ in range(4):
        ts = env.reset()
        assert env.physics.model.ptr is model
        angles.append(float(ts.observation["object_angle"][0]))
    assert len(set(angles)) == 4
    lo, hi = spec.object.initial_angle.low, spec.object.initial_angle.high
    assert all(lo <= a <= hi for a in angles)


def test_observables_are_the_spec_terms_in_order():
    spec = load("door_npg.yaml")
    env = build_env(spec)
    ts = env.reset()
    assert list(ts.observation) == list(spec.observation.names)
    assert ts.observation["arm_position"].shape == (3,)


def test_entity_observables_agree_with_the_spec_terms():
    spec = load("door_npg.yaml")
    env = build_env(spec)
    env.task.robot.observables.joint_positions.enabled = True
    env.task.object.observables.hinge_angle.enabled = True
    env.reset()
    ts = env.step(np.full(env.action_spec().shape, 0.3))
    np.testing.assert_allclose(ts.observation["robot/joint_positions"], ts.observation["joint_angles"])
    np.testing.assert_allclose(ts.observation["object/hinge_angle"], ts.observation["object_angle"])
