"""Observation terms: a function of the state, its size, labels and range (noise is a fraction of the range)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dexspec.core.terms.declare import TermFacts
from dexspec.core.terms.pose import canonical, rotation_angle
from dexspec.core.terms.state import BatchState, TermContext


@dataclass(frozen=True)
class ObservationTerm:
    """One observation term: its function, labels, range and (``facts``) what the spec language knows of it."""

    fn: Callable[[BatchState], np.ndarray]  # -> (N, size)
    labels: Callable[[TermContext], list[str]]  # one label per dimension
    span: Callable[[TermContext], np.ndarray]  # (size,) width of the term's range
    facts: TermFacts  # doc, size, sites

    @property
    def sites(self) -> tuple[str, ...]:
        return self.facts.sites


def _joint_labels(prefix: str) -> Callable[[TermContext], list[str]]:
    return lambda ctx: [f"{prefix}/{j}" for j in ctx.joint_names]


def _angle_span(ctx: TermContext) -> np.ndarray:
    return np.array([ctx.object_angle_range[1] - ctx.object_angle_range[0]])


OBSERVATION_TERMS: dict[str, ObservationTerm] = {
    "joint_angles": ObservationTerm(
        lambda s: s.qpos,
        _joint_labels("q"),
        lambda c: c.joint_range[:, 1] - c.joint_range[:, 0],
        facts=TermFacts("all joint angles of the hand (and arm joints), radians", size="joints"),
    ),
    "joint_velocities": ObservationTerm(
        lambda s: s.qvel,
        _joint_labels("qdot"),
        lambda c: 2 * c.max_velocity,
        facts=TermFacts("joint velocities, rad/s", size="joints"),
    ),
    "object_angle": ObservationTerm(
        lambda s: s.object_angle[:, None],
        lambda c: ["theta"],
        _angle_span,
        facts=TermFacts("angle of the object's sensing servo (its state joint), radians"),
    ),
    "object_angle_sincos": ObservationTerm(
        lambda s: np.stack([np.sin(s.object_angle), np.cos(s.object_angle)], axis=1),
        lambda c: ["sin_theta", "cos_theta"],
        lambda c: np.array([2.0, 2.0]),
        facts=TermFacts("sin and cos of the object angle", size=2),
    ),
    "goal_distance": ObservationTerm(
        lambda s: s.goal_distance[:, None],
        lambda c: ["d_theta"],
        _angle_span,
        facts=TermFacts("d_theta = theta_object - theta_goal, radians"),
    ),
    "goal": ObservationTerm(
        lambda s: np.broadcast_to(np.asarray(s.goal, dtype=float), s.object_angle.shape)[:, None],
        lambda c: ["theta_goal"],
        _angle_span,
        facts=TermFacts("the episode's goal of the object's state joint (radians; metres for a slide)"),
    ),
    "last_action": ObservationTerm(
        lambda s: s.last_action,
        _joint_labels("a_prev"),
        lambda c: np.full(len(c.joint_names), 2.0),
        facts=TermFacts("the previous action, normalized to [-1, 1]", size="action"),
    ),
    "arm_position": ObservationTerm(
        lambda s: s.site("wrist"),
        lambda c: ["wrist_x", "wrist_y", "wrist_z"],
        lambda c: np.full(3, c.workspace),
        facts=TermFacts("Cartesian position of the wrist, metres", size=3, sites=("wrist",)),
    ),
    "handle_position": ObservationTerm(
        lambda s: s.site("handle"),
        lambda c: ["handle_x", "handle_y", "handle_z"],
        lambda c: np.full(3, c.workspace),
        facts=TermFacts("Cartesian position of the object's handle site, metres", size=3, sites=("handle",)),
    ),
    # a free state joint (``object.joint`` names a free joint of the MJCF file)
    "object_pose": ObservationTerm(
        lambda s: np.concatenate([s.pose()[0][:, :3], canonical(s.pose()[0][:, 3:])], axis=1),
        lambda c: ["obj_x", "obj_y", "obj_z", "obj_qw", "obj_qx", "obj_qy", "obj_qz"],
        lambda c: np.concatenate([np.full(3, c.workspace), np.full(4, 2.0)]),
        facts=TermFacts(
            "a free object's position (m, station frame) and orientation quaternion w x y z (w >= 0)", size=7
        ),
    ),
    "object_orientation_error": ObservationTerm(
        lambda s: rotation_angle(s.pose()[0][:, 3:], s.pose()[1])[:, None],
        lambda c: ["orientation_error"],
        lambda c: np.array([np.pi]),
        facts=TermFacts("angle of the rotation from a free object's orientation to the goal orientation, radians"),
    ),
}

#: The terms dexspec itself declares; plugins' terms join the registry after them (core/terms/plugins.py).
BUILTIN_OBSERVATION_TERMS: tuple[str, ...] = tuple(OBSERVATION_TERMS)


def register_observation_term(name: str, term: ObservationTerm) -> ObservationTerm:
    """Add an observation term under ``name`` (how a plugin declares one, ``docs/plugins.md``); a name that is
    already declared is refused rather than replaced."""
    if name in OBSERVATION_TERMS:
        raise ValueError(f"observation term '{name}' is declared twice")
    OBSERVATION_TERMS[name] = term
    return term
