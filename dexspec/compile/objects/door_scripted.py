"""Scripted door opening for the D'Claw on the arm: approach, hook the handle, pull (slow but successful).

Importing this module registers ``DoorPull`` as the ``"door"`` controller of ``dexspec.compile.scripted``. It reads
the task's observation only (the handle position when observed, else the door's nominal geometry), so it can drive
any task with the door spec's observation, and it returns normalized position actions.

Phases (in seconds, so they hold at any control rate):
1. approach: fingers straight, the wrist moves until the tips are ``OVERREACH`` past the grip bar;
2. hook: the mid and tip joints curl, closing the tips behind the bar;
3. pull: the wrist moves back at ``PULL_SPEED`` to the end of its range, the curled fingers drag the handle along.
"""

from __future__ import annotations

import numpy as np

from ..robots import sawyer_dclaw
from ..scripted import CONTROLLERS, object_angle_from, observation_slices
from . import door

APPROACH_S = 1.5
HOOK_S = 0.8
PULL_SPEED = 0.2  # m/s
GRIP_OFFSET = 0.19  # m, wrist -> grip bar along x with the tips just past the bar (straight fingers)
CURL = (0.0, 0.5, 0.9)  # base, mid, tip of every finger while hooked


def nominal_handle_x() -> float:
    """World x of the grip bar with the door closed (when the observation has no handle position)."""
    return door.ATTACH_POS[0] - door.POST_LENGTH


class DoorPull:
    """``reset(seed)`` / ``act(observation (N, obs), t) -> (N, 10)`` for the door spec's task."""

    def __init__(self, spec):
        if spec.action.mode != "position":
            raise ValueError(
                f"spec '{spec.name}': scripted controllers command joint positions; action.mode is "
                f"'{spec.action.mode}' (use action=position for demos)"
            )
        if spec.robot.type != "sawyer_dclaw":
            raise ValueError(f"spec '{spec.name}': the door controller drives 'sawyer_dclaw', not '{spec.robot.type}'")
        parts = sawyer_dclaw.build(spec)
        self.spec = spec
        self.low, self.high = parts.ctrl_range[:, 0], parts.ctrl_range[:, 1]
        self.action_size = len(parts.joint_names)
        self.slices = observation_slices(spec, self.action_size)
        self.dt = 1.0 / spec.robot.control_rate
        self.grip_x: np.ndarray | None = None

    def reset(self, seed: int) -> None:
        self.grip_x = None

    def normalize(self, q: np.ndarray) -> np.ndarray:
        return np.clip(2.0 * (q - self.low) / (self.high - self.low) - 1.0, -1.0, 1.0)

    def _handle_x(self, observation: np.ndarray) -> np.ndarray:
        if "handle_position" in self.slices:
            return observation[:, self.slices["handle_position"]][:, 0]
        return np.full(observation.shape[0], nominal_handle_x())

    def act(self, observation: np.ndarray, t: int) -> np.ndarray:
        n = observation.shape[0]
        time = t * self.dt
        if t == 0 or self.grip_x is None or self.grip_x.shape != (n,):
            # Where to hook is decided on the closed door; the handle's later motion is the result, not the aim.
            self.grip_x = self._handle_x(observation) - GRIP_OFFSET
        q = np.zeros((n, self.action_size))
        if time < APPROACH_S:
            q[:, -1] = self.grip_x
        else:
            q[:, :9] = np.tile(CURL, 3)
            pulled = max(0.0, time - APPROACH_S - HOOK_S) * PULL_SPEED
            q[:, -1] = self.grip_x - pulled
        if "object_angle" in self.slices or "goal_distance" in self.slices:
            opened = object_angle_from(observation, self.spec, self.slices)
            # Past the goal there is nothing left to gain: hold the wrist where it is.
            hold = opened > self.spec.goal.angle
            if hold.any() and "arm_position" in self.slices:
                q[hold, -1] = observation[hold, self.slices["arm_position"]][:, 0]
        return self.normalize(q)


CONTROLLERS["door"] = DoorPull
