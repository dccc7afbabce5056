"""The task core's plant effects reach the hardware backend too: with ``randomization.action_latency`` the bus
receives the start controls first and each action one control step late."""

from __future__ import annotations

import numpy as np
import pytest

from hardware.hardware_helpers import hw_spec


def _goals_sent(*overrides: str, steps: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(start reference, (steps, joints) goals the emulator held after each step) for one constant action."""
    from dexspec.hardware.driver.task import HardwareTask

    task = HardwareTask(hw_spec("observation.noise=0", *overrides))
    try:
        task.reset(seed=0)
        start = task.safety.reference().copy()
        action = np.full(9, 0.2)
        goals = []
        for _ in range(steps):
            task.step(action)
            goals.append([task.emulator.goal_radians(i) for i in task.bus.ids])
        return start, np.array(goals)
    finally:
        task.close()


@pytest.mark.slow  # two emulated robots, reset and stepped at the control rate: ~10 s
def test_latency_holds_the_start_pose_for_one_step_then_sends_the_actions_late():
    start, plain = _goals_sent()
    start_late, late = _goals_sent("randomization.action_latency=1")
    np.testing.assert_allclose(start_late, start)
    assert np.abs(plain[0] - start).max() > 0.01  # without latency the first action moves the goals at once
    np.testing.assert_allclose(late[0], start, atol=2e-3)  # one encoder tick (0.0015 rad)
    np.testing.assert_allclose(late[1], plain[0], atol=2e-3)  # step k + 1 sends action k
