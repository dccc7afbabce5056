"""Reward terms, unweighted: ``name -> fn(state, action, params) -> (N,)``; the task weights them by the spec."""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from dexspec.core.terms.state import BatchState

RewardFn = Callable[[BatchState, np.ndarray, Mapping[str, float]], np.ndarray]


def object_angle_error(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return np.abs(s.goal_distance)


def object_angle_error_sq(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return s.goal_distance**2


def object_angle_within(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return (np.abs(s.goal_distance) < float(p["threshold"])).astype(float)


def object_opening_sq(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return (s.object_angle - s.object_initial) ** 2


def joint_velocity_norm(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return np.linalg.norm(s.qvel, axis=1)


def joint_speed_penalty(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    """ROBEL's safety-style cost: the summed joint speed above ``limit`` (rad/s), zero below it."""
    return np.clip(np.abs(s.qvel) - float(p["limit"]), 0.0, None).sum(axis=1)


def action_norm(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    return np.linalg.norm(a, axis=1)


def arm_handle_distance(s: BatchState, a: np.ndarray, p: Mapping[str, float]) -> np.ndarray:
    """Horizontal (x-y) distance from the wrist site to the door handle site, metres."""
    d = s.site("wrist")[:, :2] - s.site("handle")[:, :2]
    return np.linalg.norm(d, axis=1)


REWARD_TERMS: dict[str, RewardFn] = {
    "object_angle_error": object_angle_error,
    "object_angle_error_sq": object_angle_error_sq,
    "object_angle_within": object_angle_within,
    "object_opening_sq": object_opening_sq,
    "joint_velocity_norm": joint_velocity_norm,
    "joint_speed_penalty": joint_speed_penalty,
    "action_norm": action_norm,
    "arm_handle_distance": arm_handle_distance,
}

REWARD_SITES: dict[str, tuple[str, ...]] = {"arm_handle_distance": ("wrist", "handle")}
