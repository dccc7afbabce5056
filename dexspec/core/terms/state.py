"""The numbers every term reads: the task state of N environments after a control step."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class TermContext:
    """Constants of a compiled task that terms need (sizes, ranges, names)."""

    joint_names: tuple[str, ...]  # unprefixed, action order
    joint_range: np.ndarray  # (n, 2) physical range, for noise scaling
    max_velocity: np.ndarray  # (n,)
    object_angle_range: tuple[float, float]
    goal: float  # theta_goal, radians (metres for a slide); a drawn goal's range midpoint
    workspace: float = 0.4  # m, scale of Cartesian positions for noise


@dataclass
class BatchState:
    """Joint, object and action state of N environments; arrays are (N, ...) views or copies, never written."""

    qpos: np.ndarray  # (N, n) commanded joints' angles
    qvel: np.ndarray  # (N, n)
    object_angle: np.ndarray  # (N,)
    object_initial: np.ndarray  # (N,) the object angle at reset
    goal: float | np.ndarray  # the goal of every episode, or (N,) one drawn per episode (``goal.range``)
    last_action: np.ndarray  # (N, n) the previous normalized action (the one that produced this state)
    sites: dict[str, np.ndarray] = field(default_factory=dict)  # role -> (N, 3) world position
    # A free state joint's pose, (N, 7) x y z qw qx qy qz, and the goal orientation (4,) w x y z; None for a hinge
    # or slide. For a free object ``object_angle`` is the rotation angle to the goal (radians, ``goal`` 0).
    object_pose: np.ndarray | None = None
    goal_orientation: np.ndarray | None = None

    @property
    def goal_distance(self) -> np.ndarray:
        """d_theta = theta_object - theta_goal, (N,)."""
        return self.object_angle - self.goal

    def pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(pose (N, 7), goal orientation (4,)) of a free object; validation refuses pose terms of other joints."""
        if self.object_pose is None or self.goal_orientation is None:
            raise KeyError("this task's state joint is not a free joint: it has no pose or goal orientation")
        return self.object_pose, self.goal_orientation

    def site(self, role: str) -> np.ndarray:
        if role not in self.sites:
            raise KeyError(f"this model has no '{role}' site (known: {', '.join(self.sites) or 'none'})")
        return self.sites[role]
