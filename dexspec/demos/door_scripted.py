"""Scripted door opening for the D'Claw on the arm: approach, hook the handle, pull (slow but successful).

Importing this module registers ``DoorPull`` as the ``"door"`` controller of ``dexspec.demos.scripted``. It reads
the task's observation only (the handle position when observed, else the door's nominal geometry), so it can drive
any task with the door spec's observation, and it returns normalized position actions.

Phases, per environment, each ending when the observation shows it done (or after a time-out, in seconds so the
script holds at any control rate):
1. approach: fingers straight, the wrist moves until the tips are ``OVERREACH`` past the grip bar, against the door
   (done when the wrist stops);
2. hook: the mid and tip joints curl, closing the tips behind the bar (done when the fingers stop moving);
3. pull: the wrist moves back at ``PULL_SPEED`` to the end of its range, the curled fingers drag the handle along.
"""

from __future__ import annotations

import numpy as np

from dexspec.compile.assets.objects import door
from dexspec.compile.assets.robots import dclaw, sawyer_dclaw
from dexspec.demos.scripted import object_angle_from, observation_slices, require_position_mode

APPROACH_S = 2.0  # s, longest approach (the phase ends earlier once the wrist has arrived)
MIN_APPROACH_S = 0.8  # s, let the arm settle at the hook position
SETTLED_WRIST = 0.03  # m/s: the wrist counts as arrived (or stopped by the door) below this speed
HOOK_S = 1.0  # s, longest curl
MIN_HOOK_S = 0.3
SETTLED_JOINTS = 0.5  # rad/s: the fingers count as closed once no joint moves faster than this
PULL_SPEED = 0.2  # m/s
# m, straight fingertips' centres past the grip bar's axis before they curl: the tips rest against the door's face
# behind the bar (the frame's stop holds the door). Measured: hooking works for 0.04..0.11, the middle of that range
# opens the door furthest (~50 deg).
OVERREACH = 0.09
# wrist -> grip bar along x at the hook position: the straight claw's reach less the overreach
GRIP_OFFSET = sawyer_dclaw.CLAW_OFFSET + dclaw.FINGER_LENGTH - OVERREACH
CURL = (0.0, 0.5, 0.9)  # base, mid, tip of every finger while hooked


def nominal_handle_x() -> float:
    """World x of the grip bar with the door closed (when the observation has no handle position)."""
    return door.ATTACH_POS[0] - door.POST_LENGTH


class DoorPull:
    """``reset(seed)`` / ``act(observation (N, obs), t) -> (N, 10)`` for the door spec's task."""

    def __init__(self, spec):
        require_position_mode(spec)
        if spec.robot.type != "sawyer_dclaw":
            raise ValueError(f"spec '{spec.name}': the door controller drives 'sawyer_dclaw', not '{spec.robot.type}'")
        parts = sawyer_dclaw.build(spec)
        self.spec = spec
        self.low, self.high = parts.ctrl_range[:, 0], parts.ctrl_range[:, 1]
        self.action_size = len(parts.joint_names)
        self.slices = observation_slices(spec)
        self.dt = 1.0 / spec.robot.control_rate
        self.grip_x: np.ndarray | None = None
        self.phase = np.zeros(0, dtype=int)  # 0 approach, 1 hook, 2 pull, per environment
        self.since = np.zeros(0)  # time the current phase started, s
        self.prev_wrist: np.ndarray | None = None
        self.prev_hand: np.ndarray | None = None

    def reset(self, seed: int) -> None:
        self.grip_x = None
        self.prev_wrist = self.prev_hand = None

    def normalize(self, q: np.ndarray) -> np.ndarray:
        return np.clip(2.0 * (q - self.low) / (self.high - self.low) - 1.0, -1.0, 1.0)

    def _handle_x(self, observation: np.ndarray) -> np.ndarray:
        if "handle_position" in self.slices:
            return observation[:, self.slices["handle_position"]][:, 0]
        return np.full(observation.shape[0], nominal_handle_x())

    def _wrist_x(self, observation: np.ndarray) -> np.ndarray | None:
        if "arm_position" in self.slices:
            return observation[:, self.slices["arm_position"]][:, 0]
        if "joint_angles" in self.slices:
            return observation[:, self.slices["joint_angles"]][:, -1]  # the wrist_x set-point joint
        return None

    def _hand(self, observation: np.ndarray) -> np.ndarray | None:
        if "joint_angles" not in self.slices:
            return None
        return observation[:, self.slices["joint_angles"]][:, :9]

    @staticmethod
    def _settled(now: np.ndarray | None, before: np.ndarray | None, tolerance: float, timeout: np.ndarray):
        """Per environment: moved less than ``tolerance`` since the last step (the time-out when unobserved)."""
        if now is None or before is None:
            return timeout
        change = np.abs(now - before)
        return (change.max(axis=1) if change.ndim == 2 else change) < tolerance

    def act(self, observation: np.ndarray, t: int) -> np.ndarray:
        n = observation.shape[0]
        time = t * self.dt
        if t == 0 or self.grip_x is None or self.grip_x.shape != (n,):
            # Where to hook is decided on the closed door; the handle's later motion is the result, not the aim.
            self.grip_x = self._handle_x(observation) - GRIP_OFFSET
            self.phase = np.zeros(n, dtype=int)
            self.since = np.zeros(n)
        # Phase changes: once the motion has settled (the wrist at the hook position or stopped by the door; the
        # fingers curled or closed on the bar), or after a time-out (observations without wrist or joints).
        elapsed = time - self.since
        wrist, hand = self._wrist_x(observation), self._hand(observation)
        if t == 0 or self.prev_wrist is None:
            self.prev_wrist, self.prev_hand = wrist, hand
        settled_arm = self._settled(wrist, self.prev_wrist, SETTLED_WRIST * self.dt, elapsed >= APPROACH_S)
        settled_hand = self._settled(hand, self.prev_hand, SETTLED_JOINTS * self.dt, elapsed >= HOOK_S)
        self.prev_wrist, self.prev_hand = wrist, hand
        to_hook = (self.phase == 0) & (((elapsed >= MIN_APPROACH_S) & settled_arm) | (elapsed >= APPROACH_S))
        to_pull = (self.phase == 1) & (((elapsed >= MIN_HOOK_S) & settled_hand) | (elapsed >= HOOK_S))
        self.phase[to_pull] = 2
        self.phase[to_hook] = 1
        self.since[to_hook | to_pull] = time

        q = np.zeros((n, self.action_size))
        q[:, -1] = self.grip_x
        q[self.phase > 0, :9] = np.tile(CURL, 3)
        pulling = self.phase == 2
        q[pulling, -1] = self.grip_x[pulling] - (time - self.since[pulling]) * PULL_SPEED
        if "object_angle" in self.slices or "goal_distance" in self.slices:
            opened = object_angle_from(observation, self.spec, self.slices)
            # Past the goal there is nothing left to gain: hold the wrist where it is.
            hold = pulling & (opened > self.spec.goal.angle)
            if hold.any() and wrist is not None:
                q[hold, -1] = wrist[hold]
        return self.normalize(q)
