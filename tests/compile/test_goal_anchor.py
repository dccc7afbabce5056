"""robot.goal_anchor: measured, ROBEL's D'Claw rule: every goal and set point within one control step of motion
from the measured joint angles, so no joint outruns the speed limit even when a finger slips off a spoke."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load

from dexspec.compile.sim_task import SimVectorTask
from dexspec.schema.catalog import DCLAW_SERVO

LIMIT = DCLAW_SERVO.max_velocity


def _episode(anchor: str, n: int = 16, seed: int = 1):
    """Physics-rate joint angles (N, T, 9), and per control step the measured angles before it and the set points
    it stepped through, under uniform random actions on the valve."""
    task = SimVectorTask(load("valve_npg.yaml", f"+robot.goal_anchor={anchor}"), n, num_threads=1)
    task._record_substeps = True
    rng = np.random.default_rng(seed)
    task.reset(seed)
    angles, pairs = [], []
    for _ in range(task.spec.algorithm.horizon):
        measured = task._readings()[0].copy()
        result = task.step(rng.uniform(-1, 1, (n, task.action_size)))
        angles.append(result.info["joint_angles_substeps"][:, :, :9])
        pairs.append((measured[:, :9], task.profile.last_substeps[:, :, :9]))
    dt, period = task.info.timestep, task.control_period
    task.close()
    return np.concatenate(angles, axis=1), pairs, dt, period


def test_set_points_stay_within_one_control_step_of_the_measured_angles():
    _, pairs, _, period = _episode("measured")
    for measured, setpoints in pairs:
        assert np.all(np.abs(setpoints - measured[:, None, :]) <= LIMIT * period + 1e-9)


def test_no_joint_outruns_the_speed_limit_under_contact():
    """With contacts and random actions the default anchor lets fingers snap (peak ~5.9 rad/s, 2.8x the limit;
    docs/results/claw_limits.txt); anchored to the measured angles the peak stays at the limit."""
    anchored, _, dt, _ = _episode("measured")
    default, _, _, _ = _episode("previous")
    peak = np.abs(np.diff(anchored, axis=1)).max() / dt
    assert peak <= 1.05 * LIMIT, f"peak joint speed {peak:.2f} rad/s"
    assert np.abs(np.diff(default, axis=1)).max() / dt > 1.5 * LIMIT  # the default anchor does snap


def test_default_anchor_is_left_out_of_the_resolved_spec():
    """Runs from before the field existed keep their spec_sha256; the non-default value is recorded."""
    assert "goal_anchor" not in load("valve_npg.yaml").model_dump()["robot"]
    assert load("valve_npg.yaml", "+robot.goal_anchor=measured").model_dump()["robot"]["goal_anchor"] == "measured"


def test_the_allegro_has_no_goal_anchor():
    with pytest.raises(Exception, match="goal_anchor"):
        load("allegro_valve_npg.yaml", "+robot.goal_anchor=measured")
