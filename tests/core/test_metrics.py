"""Per-rollout task metrics on hand-made trajectories: known final error, hold, peak speed, safety counts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dexspec.core.metrics import MetricConfig, episode_metrics, hold_steps, joint_limit_margin

VALVE = MetricConfig(
    control_period=0.1, criterion="fraction_below", threshold=0.349, hold_threshold=0.1, hold_fraction=0.2
)
DOOR = MetricConfig(
    control_period=0.1,
    criterion="any_above",
    threshold=math.radians(30),
    hold_threshold=math.radians(30),
    hold_fraction=0.2,
)


def test_valve_final_and_minimum_error_and_time_to_first_success():
    # episode 0 approaches the goal, reaches 0.05 at step 6, drifts back to 0.3; episode 1 never gets near
    e0 = np.array([3.0, 2.0, 1.0, 0.5, 0.3, 0.2, 0.05, 0.1, 0.2, 0.3])
    e1 = np.full(10, 2.5)
    m = episode_metrics(np.stack([e0, e1], axis=1), np.array([True, False]), VALVE)
    assert m["final_error"] == pytest.approx([0.3, 2.5])
    assert m["min_error"] == pytest.approx([0.05, 2.5])
    assert m["time_to_success"][0] == pytest.approx(0.5)  # step index 4 (0.3 < 0.349), i.e. 5 control periods
    assert np.isnan(m["time_to_success"][1])
    assert list(m["success"]) == [1.0, 0.0]


def test_hold_needs_the_whole_last_fifth_within_tolerance():
    T = 10  # the last 2 steps are judged
    holds = np.r_[np.full(8, 1.0), 0.05, 0.09]
    slips = np.r_[np.full(8, 0.05), 0.05, 0.15]  # within tolerance most of the time, but not at the very end
    m = episode_metrics(np.stack([holds, slips], axis=1), np.array([True, True]), VALVE)
    assert list(m["hold"]) == [1.0, 0.0]
    assert hold_steps(T, 0.2) == 2 and hold_steps(40, 0.2) == 8 and hold_steps(3, 0.0) == 1


def test_peak_object_speed_counts_the_first_step_from_the_start_angle():
    angle = np.array([[0.2], [0.3], [0.25], [0.25]])  # started at 0.0: the first step moved 0.2 rad in 0.1 s
    info = {"object_angle": angle, "object_opening": angle - 0.0}
    m = episode_metrics(np.abs(np.pi - angle), np.array([False]), VALVE, info)
    assert m["peak_object_speed"][0] == pytest.approx(2.0)


def test_safety_counts_joint_speed_and_limit_proximity():
    qvel = np.zeros((5, 1, 3))
    qvel[1, 0, 2] = 1.5  # one joint too fast at two steps
    qvel[3, 0, 0] = -1.2
    rng = np.array([[-1.0, 1.0]] * 3)
    qpos = np.zeros((5, 1, 3))
    qpos[4, 0, 1] = 1.0 - math.radians(2)  # 2 deg from the upper limit at the last step
    margin = np.stack([joint_limit_margin(q, rng) for q in qpos])
    m = episode_metrics(np.ones((5, 1)), np.array([False]), VALVE, {"qvel": qvel, "joint_limit_margin": margin})
    assert m["joint_speed_steps"][0] == 2 and m["joint_limit_steps"][0] == 1


def test_door_opening_metrics_and_hold_above_thirty_degrees():
    opening = np.radians(np.array([[0, 10, 25, 35, 40, 45, 44, 43, 42, 41], [0, 10, 40, 50, 40, 30, 20, 10, 5, 0]])).T
    m = episode_metrics(opening, np.array([True, True]), DOOR)
    assert m["final_opening"] == pytest.approx(np.radians([41, 0]))
    assert m["max_opening"] == pytest.approx(np.radians([45, 50]))
    assert list(m["hold"]) == [1.0, 0.0]  # the second opened the door and let it fall shut
    assert m["time_to_success"] == pytest.approx([0.4, 0.3])


def test_metrics_without_info_are_nan_not_invented():
    m = episode_metrics(np.ones((4, 2)), np.zeros(2, bool), VALVE)
    assert np.isnan(m["peak_object_speed"]).all() and np.isnan(m["joint_speed_steps"]).all()
