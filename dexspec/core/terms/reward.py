"""Reward terms, unweighted: ``name -> fn(state, action, params) -> (N,)``; the task weights them by the spec.

A new term is one decorated function here (plus its test): ``@reward_term(TermFacts(doc, params, needs_any, ...))``
registers it under the function's name; then ``python -m dexspec.core.terms.vocabulary`` regenerates what the spec
language and the docs read.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from dexspec.core.terms.declare import OBJECT_POSE, OBJECT_STATE, TermFacts
from dexspec.core.terms.pose import rotation_angle
from dexspec.core.terms.state import BatchState

RewardFn = Callable[[BatchState, np.ndarray, Mapping[str, float]], np.ndarray]

REWARD_TERMS: dict[str, RewardFn] = {}
REWARD_FACTS: dict[str, TermFacts] = {}
REWARD_SITES: dict[str, tuple[str, ...]] = {}  # term -> model site roles it reads


def reward_term(facts: TermFacts) -> Callable[[RewardFn], RewardFn]:
    """Register a reward term under its function's name, with what the spec language needs to know of it.

    The built-in terms and the plugins' (``dexspec.terms`` entry points, ``docs/plugins.md``) use this one
    decorator; a name declared twice is refused rather than silently replacing the first function."""

    def register(fn: RewardFn) -> RewardFn:
        if fn.__name__ in REWARD_TERMS:
            raise ValueError(f"reward term '{fn.__name__}' is declared twice ({fn.__module__} declares it again)")
        REWARD_TERMS[fn.__name__] = fn
        REWARD_FACTS[fn.__name__] = facts
        if facts.sites:
            REWARD_SITES[fn.__name__] = facts.sites
        return fn

    return register


@reward_term(TermFacts("|d_theta|, d_theta = theta_object - theta_goal", needs_any=OBJECT_STATE))
def object_angle_error(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return np.abs(s.goal_distance)


@reward_term(TermFacts("d_theta^2", needs_any=OBJECT_STATE))
def object_angle_error_sq(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return s.goal_distance**2


@reward_term(TermFacts("1 if |d_theta| < threshold else 0", params={"threshold": "angle"}, needs_any=OBJECT_STATE))
def object_angle_within(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return (np.abs(s.goal_distance) < float(p["threshold"])).astype(float)


@reward_term(
    TermFacts(
        "(theta_object - theta_initial)^2: the paper's literal opening term, measured from the closed angle",
        needs_any=OBJECT_STATE,
    )
)
def object_opening_sq(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return (s.object_angle - s.object_initial) ** 2


@reward_term(
    TermFacts("||q_dot||_2 of the hand joints (r3's control cost)", needs_any=("joint_angles", "joint_velocities"))
)
def joint_velocity_norm(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return np.linalg.norm(s.qvel, axis=1)


@reward_term(
    TermFacts(
        "sum over joints of max(0, |q_dot| - limit), rad/s: ROBEL's safety-style joint speed cost",
        params={"limit": "float"},
        needs_any=("joint_angles", "joint_velocities"),
    )
)
def joint_speed_penalty(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    """ROBEL's safety-style cost: the summed joint speed above ``limit`` (rad/s), zero below it."""
    return np.clip(np.abs(s.qvel) - float(p["limit"]), 0.0, None).sum(axis=1)


@reward_term(TermFacts("||a||_2 of the normalized action", needs_any=("last_action", "joint_angles")))
def action_norm(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return np.linalg.norm(a, axis=1)


@reward_term(
    TermFacts(
        "x_arm - x_door: horizontal distance from the wrist to the handle, metres",
        needs_any=("arm_position",),
        sites=("wrist", "handle"),
    )
)
def arm_handle_distance(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    """Horizontal (x-y) distance from the wrist site to the object's handle site, metres."""
    d = s.site("wrist")[:, :2] - s.site("handle")[:, :2]
    return np.linalg.norm(d, axis=1)


# ---------------------------------------------------------------- terms over the names of an MJCF object


@reward_term(
    TermFacts(
        "|q_joint - goal|: the named state joint's position error to the episode's goal (hinge: rad, slide: m)",
        params={"joint": "joint"},
        needs_any=OBJECT_STATE,
    )
)
def joint_goal_error(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    """The state joint's distance to the goal; `dexspec validate` checks that ``joint`` names the state joint and
    that the goal is in its unit (a hinge's in radians, a slide's in metres)."""
    return np.abs(s.goal_distance)


@reward_term(
    TermFacts(
        "||x_a - x_b||: distance between two named sites of the object, metres",
        params={"a": "site", "b": "site"},
    )
)
def site_distance(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return np.linalg.norm(s.site(str(p["a"])) - s.site(str(p["b"])), axis=1)


@reward_term(TermFacts("z of the named body's origin above the floor, metres", params={"body": "body"}))
def body_height(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return s.site(f"body:{p['body']}")[:, 2].copy()


@reward_term(
    TermFacts(
        "angle of the rotation from a free object's orientation to goal.orientation, radians (in-hand reorientation)",
        needs_any=OBJECT_POSE,
    )
)
def object_orientation_error(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    """The relative rotation's angle in [0, pi]; `dexspec validate` checks that the state joint is free."""
    pose, goal = s.pose()
    return rotation_angle(pose[:, 3:], goal)


@reward_term(
    TermFacts(
        "1 if a free object's orientation error is below threshold else 0",
        params={"threshold": "angle"},
        needs_any=OBJECT_POSE,
    )
)
def object_orientation_within(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    pose, goal = s.pose()
    return (rotation_angle(pose[:, 3:], goal) < float(p["threshold"])).astype(float)


#: The terms dexspec itself declares (above); plugins' terms join the registries after them (core/terms/plugins.py).
BUILTIN_REWARD_TERMS: tuple[str, ...] = tuple(REWARD_TERMS)
