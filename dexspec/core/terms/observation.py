"""Observation terms: a function of the state, its size, labels and range (noise is a fraction of the range)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dexspec.core.terms.state import BatchState, TermContext


@dataclass(frozen=True)
class ObservationTerm:
    fn: Callable[[BatchState], np.ndarray]  # -> (N, size)
    labels: Callable[[TermContext], list[str]]  # one label per dimension
    span: Callable[[TermContext], np.ndarray]  # (size,) width of the term's range
    sites: tuple[str, ...] = ()  # site roles it reads (the task computes kinematics only when needed)


def _joint_labels(prefix: str) -> Callable[[TermContext], list[str]]:
    return lambda ctx: [f"{prefix}/{j}" for j in ctx.joint_names]


def _angle_span(ctx: TermContext) -> np.ndarray:
    return np.array([ctx.object_angle_range[1] - ctx.object_angle_range[0]])


OBSERVATION_TERMS: dict[str, ObservationTerm] = {
    "joint_angles": ObservationTerm(
        lambda s: s.qpos, _joint_labels("q"), lambda c: c.joint_range[:, 1] - c.joint_range[:, 0]
    ),
    "joint_velocities": ObservationTerm(lambda s: s.qvel, _joint_labels("qdot"), lambda c: 2 * c.max_velocity),
    "object_angle": ObservationTerm(lambda s: s.object_angle[:, None], lambda c: ["theta"], _angle_span),
    "object_angle_sincos": ObservationTerm(
        lambda s: np.stack([np.sin(s.object_angle), np.cos(s.object_angle)], axis=1),
        lambda c: ["sin_theta", "cos_theta"],
        lambda c: np.array([2.0, 2.0]),
    ),
    "goal_distance": ObservationTerm(lambda s: s.goal_distance[:, None], lambda c: ["d_theta"], _angle_span),
    "last_action": ObservationTerm(
        lambda s: s.last_action, _joint_labels("a_prev"), lambda c: np.full(len(c.joint_names), 2.0)
    ),
    "arm_position": ObservationTerm(
        lambda s: s.site("wrist"),
        lambda c: ["wrist_x", "wrist_y", "wrist_z"],
        lambda c: np.full(3, c.workspace),
        sites=("wrist",),
    ),
    "handle_position": ObservationTerm(
        lambda s: s.site("handle"),
        lambda c: ["handle_x", "handle_y", "handle_z"],
        lambda c: np.full(3, c.workspace),
        sites=("handle",),
    ),
}
