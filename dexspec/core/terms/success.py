"""Success signals (per step) and the episode criteria over them."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dexspec.core.terms.declare import OBJECT_POSE, OBJECT_STATE, TermFacts
from dexspec.core.terms.pose import rotation_angle
from dexspec.core.terms.state import BatchState

SUCCESS_SIGNALS: dict[str, Callable[[BatchState], np.ndarray]] = {
    "object_angle_error": lambda s: np.abs(s.goal_distance),
    "object_opening": lambda s: s.object_angle - s.object_initial,
    "object_orientation_error": lambda s: rotation_angle(s.pose()[0][:, 3:], s.pose()[1]),
}
SUCCESS_FACTS: dict[str, TermFacts] = {
    "object_angle_error": TermFacts("|d_theta| to the goal, radians", needs_any=OBJECT_STATE),
    "object_opening": TermFacts(
        "theta_object - theta_initial (the opening from closed), radians", needs_any=OBJECT_STATE
    ),
    "object_orientation_error": TermFacts(
        "angle of the rotation from a free object's orientation to goal.orientation, radians", needs_any=OBJECT_POSE
    ),
}


def episode_success(signals: np.ndarray, criterion: str, threshold: float, min_fraction: float) -> np.ndarray:
    """(T, N) per-step signals -> (N,) bool.

    ``fraction_below``: the signal is below the threshold in at least ``min_fraction`` of the steps;
    ``any_above``: it exceeds the threshold at some step.
    """
    signals = np.asarray(signals, dtype=float)
    if signals.ndim == 1:
        signals = signals[:, None]
    if criterion == "fraction_below":
        return np.mean(signals < threshold, axis=0) >= min_fraction
    if criterion == "any_above":
        return np.any(signals > threshold, axis=0)
    raise ValueError(f"unknown success criterion '{criterion}' (expected fraction_below or any_above)")
