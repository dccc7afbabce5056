"""The batched simulated task: stability on every owned spec, determinism, cheap resets, action modes, noise,
randomization."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load

from dexspec.compile.sim_task import SimVectorTask
from dexspec.core.task import VectorTask
from dexspec.schema import sizes

OWNED = [
    ("valve_npg.yaml", ()),
    ("valve_dapg.yaml", ()),
    ("valve_dapg_wide.yaml", ()),
    ("foam_valve_npg.yaml", ()),
    ("box_npg.yaml", ()),
    ("box_dapg.yaml", ()),
    ("valve_npg.yaml", ("sim2real=C",)),
    ("valve_npg.yaml", ("action=torque",)),
    ("valve_npg.yaml", ("action=acceleration", "robot.control_rate=40Hz")),
    ("valve_npg.yaml", ("action=velocity", "reward=r3", "sim2real=B")),
    ("valve_npg.yaml", ("action=torque_rate",)),
    ("box_npg.yaml", ("action=torque", "sim2real=C")),
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "overrides"), OWNED)
def test_1000_random_steps_without_nan_or_warnings(name, overrides):
    spec = load(name, *overrides)
    task = SimVectorTask(spec, 2)
    assert isinstance(task, VectorTask)
    assert task.observation_size == sizes.observation_size(spec) == len(task.observation_names)
    assert task.action_size == sizes.action_size(spec)
    assert abs(task.control_period - 1.0 / spec.robot.control_rate) < 1e-12
    obs = task.reset(0)
    assert obs.shape == (2, task.observation_size)
    rng = np.random.default_rng(1)
    for _ in range(1000):
        result = task.step(rng.uniform(-1, 1, (2, task.action_size)))
        assert np.isfinite(result.observation).all() and np.isfinite(result.reward).all()
    assert task.warnings == 0
    assert result.reward_terms.shape == (2, len(spec.reward))


def _trajectory(task, seed: int, steps: int = 15) -> np.ndarray:
    obs = [task.reset(seed)]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs.append(task.step(rng.uniform(-1, 1, (task.num_envs, task.action_size))).observation)
    return np.array(obs)


def test_same_seed_same_trajectory_and_another_seed_differs():
    spec = load("valve_npg.yaml", "sim2real=B", "observation.noise=0.02", "object.initial_angle=[-45deg,45deg]")
    a = _trajectory(SimVectorTask(spec, 3), seed=7)
    task = SimVectorTask(spec, 3, num_threads=1)
    b = _trajectory(task, seed=7)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(_trajectory(task, seed=8), a)


def test_reset_does_not_recompile_and_restores_the_start_state():
    spec = load("valve_npg.yaml")
    task = SimVectorTask(spec, 4)
    model, batch = task.model, task.batch
    first = task.reset(0)
    for _ in range(5):
        task.step(np.ones((4, task.action_size)))
    again = task.reset(0)
    assert task.model is model and task.batch is batch
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(task._qvel, 0.0)


@pytest.mark.slow
def test_init_angle_overrides_the_initial_distribution():
    spec = load("valve_dapg_wide.yaml")
    task = SimVectorTask(spec, 5)
    obs = task.reset(0)
    theta = obs[:, task.observation_names.index("theta")]
    assert np.all(np.abs(theta) <= np.pi / 4) and np.ptp(theta) > 0
    obs = task.reset(0, init_angle=0.3)
    np.testing.assert_allclose(obs[:, task.observation_names.index("theta")], 0.3)
    np.testing.assert_allclose(obs[:, task.observation_names.index("d_theta")], 0.3 - spec.goal.angle)


@pytest.mark.parametrize("mode", ["position", "velocity", "acceleration", "torque", "torque_rate"])
def test_each_action_mode_moves_the_joints_in_the_commanded_direction(mode):
    spec = load("valve_npg.yaml", f"action={mode}")
    task = SimVectorTask(spec, 1)
    task.reset(0)
    q0 = task._qpos[0, task.qpos_idx].copy()
    action = np.zeros((1, task.action_size))
    if mode == "position":  # hold the other joints where they are
        lo, hi = task.info.robot.ctrl_range[:, 0], task.info.robot.ctrl_range[:, 1]
        action[0] = 2 * (q0 - lo) / (hi - lo) - 1
    action[0, 1] = 1.0  # finger 0 mid joint: positive curls it inwards, free of the valve
    action[0, 4] = -1.0  # finger 1 mid joint the other way
    for _ in range(5):
        task.step(action)
    dq = task._qpos[0, task.qpos_idx] - q0
    assert dq[1] > 0.05 and dq[4] < -0.05, (mode, dq)


def test_set_noise_perturbs_observations_within_the_fraction_of_range():
    spec = load("valve_npg.yaml")
    task = SimVectorTask(spec, 64)
    clean = task.reset(0)
    task.set_noise(0.05, 0.0)
    noisy = task.reset(0)
    bound = 0.05 * task.core.terms.observation_span
    assert np.all(np.abs(noisy - clean) <= bound + 1e-12)
    assert np.all(np.abs(noisy - clean).max(axis=0) > 0.5 * bound)
    with pytest.raises(ValueError):
        task.set_noise(1.5, 0.0)


def test_randomization_writes_per_env_parameters_within_the_ranges():
    spec = load("valve_npg.yaml", "sim2real=B", "+randomization.damping=[0.8,1.2]")
    task = SimVectorTask(spec, 16)
    task.reset(3)
    m = task.model
    ids = task.act_ids
    kp = task.batch.expanded("actuator_gainprm")[:, ids, 0] / m.actuator_gainprm[ids, 0]
    kd = task.batch.expanded("actuator_biasprm")[:, ids, 2] / m.actuator_biasprm[ids, 2]
    friction = task.batch.expanded("geom_friction")[:, :, 0] / m.geom_friction[:, 0]
    damping = task.batch.expanded("dof_damping")[:, task.dof_idx] / m.dof_damping[task.dof_idx]
    for values, (lo, hi) in ((kp, (0.5, 1.5)), (kd, (0.5, 1.5)), (friction, (0.5, 1.5)), (damping, (0.8, 1.2))):
        assert values.min() >= lo - 1e-12 and values.max() <= hi + 1e-12
        assert np.ptp(values[:, 0]) > 0.1 * (hi - lo)  # differs between envs
        np.testing.assert_allclose(values, np.broadcast_to(values[:, :1], values.shape))  # one multiplier an env
    before = kp.copy()
    task.reset(4)
    after = task.batch.expanded("actuator_gainprm")[:, ids, 0] / m.actuator_gainprm[ids, 0]
    assert not np.allclose(before, after)  # redrawn every reset
    assert task.physics_parameters["kp"].shape == (16,)


def test_previous_action_in_state_appends_last_action():
    spec = load("valve_npg.yaml", "sim2real=C")
    task = SimVectorTask(spec, 2)
    task.reset(0)
    a = np.random.default_rng(0).uniform(-1, 1, (2, task.action_size))
    obs = task.step(a).observation
    np.testing.assert_allclose(obs[:, -task.action_size :], a)


def test_action_noise_perturbs_the_commanded_targets_within_bounds():
    spec = load("valve_npg.yaml", "action.noise=0.1")
    task = SimVectorTask(spec, 32)
    task.reset(0)
    task.step(np.zeros((32, task.action_size)))
    lo, hi = task.info.robot.ctrl_range[:, 0], task.info.robot.ctrl_range[:, 1]
    target = task.core.mapper.target  # the goal; the actuators' set points ramp towards it (profile velocity)
    mid = (lo + hi) / 2
    deviation = np.abs(target - mid) / (hi - lo)  # fraction of the range
    assert deviation.max() <= 0.1 + 1e-12 and deviation.max() > 0.05
    assert np.all(task.core.last_action == 0.0)  # the policy's action is observed, not the noisy one


def test_substep_recording_gives_the_physics_rate_joint_trace_of_the_same_trajectory():
    spec = load("valve_npg.yaml", "action=torque")
    plain, traced = SimVectorTask(spec, 2), SimVectorTask(spec, 2)
    traced.set_substep_recording(True)
    plain.reset(0)
    traced.reset(0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        a = rng.uniform(-1, 1, (2, plain.action_size))
        r1, r2 = plain.step(a), traced.step(a)
    np.testing.assert_array_equal(r1.observation, r2.observation)
    trace = r2.info["joint_angles_substeps"]
    assert trace.shape == (2, traced.frame_skip, traced.action_size)
    np.testing.assert_array_equal(trace[:, -1], r2.observation[:, : traced.action_size])
    assert np.ptp(trace, axis=1).max() > 0  # the joints move inside the control period
    assert "joint_angles_substeps" not in r1.info
