"""Held-out plant effects in the simulated task: each changes the joint trajectory the way its field claims
(action latency, servo deadband, a weaker servo), a degenerate range is one fixed plant, and the effects at their
defaults leave trajectories as they were."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load

from dexspec.compile import build_env
from dexspec.compile.sim_task import SimVectorTask

N_JOINTS = 9  # the D'Claw
BASE_JOINTS = [0, 3, 6]  # the fingers' base (abduction) joints: horizontal axes, no gravity load at the reset pose
MID_JOINTS = [1, 4, 7]


def _task(*overrides: str, n: int = 2) -> SimVectorTask:
    return SimVectorTask(load("valve_npg.yaml", *overrides), n, num_threads=1)


def _position_action(task: SimVectorTask, goal: np.ndarray) -> np.ndarray:
    """The position-mode action whose goal is ``goal`` (rad per joint)."""
    lo, hi = task.info.robot.ctrl_range.T
    return 2 * (goal - lo) / (hi - lo) - 1


def _joints(task: SimVectorTask, actions) -> np.ndarray:
    """(steps, N, joints): the joint angles after each action."""
    return np.array([task.step(a).info["qpos"] for a in actions])


@pytest.mark.parametrize("mode", ["position", "velocity"])
def test_latency_applies_the_action_of_one_step_ago_and_starts_from_the_start_controls(mode):
    plain, late = _task(f"action={mode}"), _task(f"action={mode}", "randomization.action_latency=1")
    plain.reset(0)
    late.reset(0)
    start = plain.state().qpos
    hold = _position_action(plain, start) if mode == "position" else np.zeros_like(start)  # the start controls
    actions = np.random.default_rng(0).uniform(-1, 1, (6, 2, N_JOINTS))
    expected = _joints(plain, [hold, *actions[:-1]])  # no latency: hold first, then action k at step k + 1
    got = _joints(late, actions)
    np.testing.assert_allclose(got, expected, atol=1e-9)
    fresh = _task(f"action={mode}")
    fresh.reset(0)
    assert np.abs(fresh.step(actions[0]).info["qpos"] - got[0]).max() > 0.01  # the first action itself is not applied


def test_latency_is_in_the_task_core_so_the_composer_environment_has_it_too():
    spec = load("valve_npg.yaml", "randomization.action_latency=2")
    env, batched = build_env(spec, seed=3), SimVectorTask(spec, 1, num_threads=1)
    env.reset()
    batched.reset(3)
    for a in np.random.default_rng(1).uniform(-1, 1, (5, N_JOINTS)):
        env.step(a)
        result = batched.step(a[None])
        np.testing.assert_allclose(env.task.state(env.physics).qpos, result.info["qpos"], atol=1e-9)


def _settled_motion(band: float, delta: float, steps: int = 15) -> np.ndarray:
    """Joint motion from the reset pose after a goal change of ``delta`` on the base and mid joints."""
    task = _task(f"randomization.deadband={band}", n=1)
    task.reset(0, init_angle=0.0)
    start = task.state().qpos[0].copy()
    goal = start.copy()
    goal[BASE_JOINTS] += delta
    a = _position_action(task, goal)[None]
    return _joints(task, [a] * steps)[-1, 0] - start


def test_deadband_ignores_a_goal_change_inside_the_band_and_moves_by_the_excess_of_a_larger_one():
    band = 0.05
    small, large = _settled_motion(band, 0.03), _settled_motion(band, 0.08)
    free_small = _settled_motion(0.0, 0.03)  # how far the servo moves for a 0.03 rad goal change without a band
    np.testing.assert_allclose(small[BASE_JOINTS], 0.0, atol=1e-3)
    np.testing.assert_allclose(large[BASE_JOINTS], free_small[BASE_JOINTS], atol=2e-3)  # 0.08 - 0.05 = 0.03
    assert free_small[BASE_JOINTS].min() > 0.025


def test_deadband_lets_a_loaded_joint_yield_until_its_error_exceeds_the_band():
    # the mid joints hold the fingers against gravity: inside the band the servo does not push back
    band, held = 0.05, _settled_motion(0.0, 0.0)
    sag = np.abs(_settled_motion(band, 0.0)[MID_JOINTS])
    assert np.all(sag > band) and np.all(sag <= band + np.abs(held[MID_JOINTS]) + 1e-3)


def test_deadband_in_velocity_mode_does_not_move_a_joint_for_a_small_command():
    task = _task("action=velocity", "randomization.deadband=0.05", n=1)
    task.reset(0, init_angle=0.0)
    start = task.state().qpos[0].copy()
    a = np.zeros((1, N_JOINTS))
    a[0, BASE_JOINTS] = 0.1  # 0.1 * 2.094 rad/s * 0.1 s = 0.021 rad of goal per step: two steps stay in the band
    moved = _joints(task, [a, a])[:, 0, BASE_JOINTS] - start[BASE_JOINTS]
    np.testing.assert_allclose(moved, 0.0, atol=1e-3)


@pytest.mark.parametrize("mode", ["position", "torque"])
def test_weak_servo_halves_the_actuator_force_limit(mode):
    task = _task(f"action={mode}", "randomization.max_torque=[0.5,0.5]")
    task.reset(0)
    ids = task.act_ids
    nominal = task.model.actuator_forcerange[ids]
    np.testing.assert_array_equal(
        task.batch.expanded("actuator_forcerange")[:, ids], np.broadcast_to(nominal * 0.5, (2, *nominal.shape))
    )
    assert task.physics_parameters["max_torque"].tolist() == [0.5, 0.5]


def _pushed(mode: str, scale: float, steps: int, *extra: str) -> tuple[np.ndarray, np.ndarray]:
    """(mid-joint motion, mid-joint actuator force) after pressing the fingers' mid joints into the valve."""
    task = _task(f"action={mode}", f"randomization.max_torque=[{scale},{scale}]", *extra, n=1)
    force = task.batch.bind("actuator_force")
    task.reset(0, init_angle=0.0)
    start = task.state().qpos[0].copy()
    a = _position_action(task, start) if mode == "position" else np.zeros(N_JOINTS)
    a[MID_JOINTS] = 1.0
    motion = _joints(task, [a[None]] * steps)[-1, 0] - start
    return motion[MID_JOINTS], force[0, task.act_ids[MID_JOINTS]].copy()


def test_weak_servo_pressing_into_the_valve_saturates_at_half_the_force_and_moves_less():
    strong, strong_force = _pushed("position", 1.0, 15)
    weak, weak_force = _pushed("position", 0.5, 15)
    max_torque = 3.0  # N m, the D'Claw servo (catalog.DCLAW_SERVO)
    np.testing.assert_allclose(strong_force, max_torque, rtol=1e-6)  # the nominal servo is at its limit too
    np.testing.assert_allclose(weak_force, 0.5 * max_torque, rtol=1e-6)
    assert np.all(weak < strong - 0.03)  # the finger sinks less far into the contact


def test_measured_goal_anchor_caps_the_pressing_force_at_kp_times_one_step():
    """ROBEL's goal window (robot.goal_anchor: measured) keeps the set point within max_velocity x control period
    (0.21 rad) of a blocked finger, so with dexspec's soft position loop (kp 4 N m/rad) the finger pushes with
    0.84 N m, 28% of the servo's 3 N m: the reason the window is not the default (docs/dclaw.md)."""
    from dexspec.schema.catalog import DCLAW_SERVO

    _, force = _pushed("position", 1.0, 15, "++robot.goal_anchor=measured")
    np.testing.assert_allclose(force, DCLAW_SERVO.kp * DCLAW_SERVO.max_velocity * 0.1, rtol=1e-3)  # 10 Hz


def test_weak_servo_in_torque_mode_scales_the_motor_and_accelerates_a_joint_less():
    strong, _ = _pushed("torque", 1.0, 1)
    weak, weak_force = _pushed("torque", 0.5, 1)
    assert np.all(weak < strong - 0.03) and np.all(weak > 0)  # same no-load speed, half the torque to get there
    assert np.all(np.abs(weak_force) <= 1.5 + 1e-9)


def test_a_degenerate_range_is_exactly_that_fixed_plant():
    task = _task("randomization.kp=[0.35,0.35]", "randomization.kd=[1.8,1.8]", "randomization.friction=2.0", n=4)
    for seed in (0, 1):
        task.reset(seed)
        params = task.physics_parameters
        assert {k: set(v.tolist()) for k, v in params.items()} == {"kp": {0.35}, "kd": {1.8}, "friction": {2.0}}
        ids, m = task.act_ids, task.model
        gain = task.batch.expanded("actuator_gainprm")[:, ids, 0]
        np.testing.assert_array_equal(gain, np.broadcast_to(m.actuator_gainprm[ids, 0] * 0.35, gain.shape))
        damping = task.batch.expanded("actuator_biasprm")[:, ids, 2]
        np.testing.assert_array_equal(damping, np.broadcast_to(m.actuator_biasprm[ids, 2] * 1.8, damping.shape))


def test_plant_effects_at_neutral_values_leave_the_trajectory_byte_identical():
    # latency 0, deadband 0 and a force-limit multiplier of exactly 1 are the plant without the effects
    plain = _task()
    neutral = _task("randomization.action_latency=0", "randomization.deadband=0", "randomization.max_torque=[1,1]")
    actions = np.random.default_rng(2).uniform(-1, 1, (10, 2, N_JOINTS))
    traces = []
    for task in (plain, neutral):
        obs = task.reset(5, init_angle=np.array([0.02, -0.03]))  # no start-angle draw: the randomizer draws first
        traces.append(np.concatenate([obs[None], [task.step(a).observation for a in actions]]))
    assert traces[0].tobytes() == traces[1].tobytes()
