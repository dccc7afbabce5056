"""Per-rollout task metrics: what a single number of "success" hides.

The paper's criterion (|d_theta| < 20 deg for 20% of the steps) is met by chance surprisingly often and says little
about whether the object reaches the goal and stays there. These metrics are computed for every episode, in
simulation and on hardware alike, from the per-step signals every task returns (`StepResult.success_signal` and the
``info`` arrays `TaskCore.finish_step` adds: ``object_angle``, ``object_opening``, ``qvel``, ``joint_limit_margin``).
They are numpy only, so the hardware task and the runtime share them.

Two families, chosen by the spec's success criterion:

- ``fraction_below`` (turn-to-goal tasks: the signal is the goal error |d_theta|): ``final_error``, ``min_error`` and
  ``hold`` (|d_theta| below ``evaluation.hold.threshold``, ROBEL's 0.1 rad goal tolerance, over the last
  ``evaluation.hold.fraction`` of the episode);
- ``any_above`` (opening tasks: the signal is the opening): ``final_opening``, ``max_opening`` and ``hold`` (above the
  success threshold, 30 deg, over the last fraction).

Both carry ``success`` (the paper's), ``time_to_success`` (seconds to the first step that meets the per-step
threshold; NaN if never), ``peak_object_speed`` (rad/s), and ROBEL's safety counts ``joint_limit_steps`` (steps with
a joint within 5 deg of a limit) and ``joint_speed_steps`` (steps with a joint faster than 1 rad/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LIMIT_MARGIN = math.radians(5.0)  # ROBEL: a joint this close to its limit counts as a safety violation
SPEED_LIMIT = 1.0  # rad/s: ROBEL's joint-speed safety bound
HOLD_THRESHOLD = 0.1  # rad: ROBEL's goal tolerance

# Every metric name any task produces, in the order of the metrics.csv evaluation columns.
METRIC_NAMES = (
    "success",
    "hold",
    "final_error",
    "min_error",
    "final_opening",
    "max_opening",
    "time_to_success",
    "peak_object_speed",
    "joint_limit_steps",
    "joint_speed_steps",
)


@dataclass(frozen=True)
class MetricConfig:
    """The spec's numbers that the metrics read (see `from_spec`)."""

    control_period: float
    criterion: str  # fraction_below | any_above
    threshold: float  # the success criterion's per-step threshold
    hold_threshold: float
    hold_fraction: float

    @classmethod
    def from_spec(cls, spec) -> MetricConfig:
        hold = spec.evaluation.hold
        success = spec.success
        if hold.threshold is not None:
            hold_threshold = float(hold.threshold)
        else:
            hold_threshold = HOLD_THRESHOLD if success.criterion == "fraction_below" else float(success.threshold)
        return cls(
            control_period=1.0 / float(spec.robot.control_rate),
            criterion=success.criterion,
            threshold=float(success.threshold),
            hold_threshold=hold_threshold,
            hold_fraction=float(hold.fraction),
        )


def hold_steps(horizon: int, fraction: float) -> int:
    """How many final steps the hold is judged over: ``fraction`` of the episode, at least one step."""
    return max(1, math.ceil(fraction * horizon - 1e-9))


def episode_metrics(
    signal: np.ndarray,
    success: np.ndarray,
    config: MetricConfig,
    info: dict[str, np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """(T, N) per-step signals (+ optional (T, N[, n]) info arrays) -> {name: (N,) per-episode value}.

    Metrics whose inputs a task does not report (a toy task without ``info``) are NaN, never invented.
    """
    signal = np.asarray(signal, dtype=float)
    if signal.ndim == 1:
        signal = signal[:, None]
    T, N = signal.shape
    info = info or {}
    last = signal[-hold_steps(T, config.hold_fraction) :]
    out: dict[str, np.ndarray] = {"success": np.asarray(success, dtype=float).reshape(N)}
    if config.criterion == "any_above":
        met = signal > config.threshold
        out["hold"] = np.all(last > config.hold_threshold, axis=0).astype(float)
        out["final_opening"] = signal[-1].copy()
        out["max_opening"] = signal.max(axis=0)
    else:
        met = signal < config.threshold
        out["hold"] = np.all(last < config.hold_threshold, axis=0).astype(float)
        out["final_error"] = signal[-1].copy()
        out["min_error"] = signal.min(axis=0)
    first = np.argmax(met, axis=0).astype(float)
    out["time_to_success"] = np.where(met.any(axis=0), (first + 1.0) * config.control_period, np.nan)
    out["peak_object_speed"] = _peak_speed(info, config.control_period, N)
    qvel = info.get("qvel")
    margin = info.get("joint_limit_margin")
    nan = np.full(N, np.nan)
    out["joint_speed_steps"] = (
        nan if qvel is None else np.sum(np.max(np.abs(np.asarray(qvel)), axis=2) > SPEED_LIMIT, axis=0).astype(float)
    )
    out["joint_limit_steps"] = (
        nan if margin is None else np.sum(np.asarray(margin) < LIMIT_MARGIN, axis=0).astype(float)
    )
    return out


def _peak_speed(info: dict[str, np.ndarray], period: float, n: int) -> np.ndarray:
    """Max |d angle / dt| over the episode, the first step measured from the start angle."""
    angle, opening = info.get("object_angle"), info.get("object_opening")
    if angle is None:
        return np.full(n, np.nan)
    angle = np.asarray(angle, dtype=float)
    start = angle[:1] - np.asarray(opening, dtype=float)[:1] if opening is not None else angle[:1]
    return np.max(np.abs(np.diff(np.concatenate([start, angle]), axis=0)), axis=0) / period


def joint_limit_margin(qpos: np.ndarray, joint_range: np.ndarray) -> np.ndarray:
    """(N, n) joint angles, (n, 2) range -> (N,) distance of the joint nearest to one of its limits (rad)."""
    qpos = np.asarray(qpos, dtype=float)
    low, high = joint_range[:, 0], joint_range[:, 1]
    return np.min(np.minimum(qpos - low, high - qpos), axis=1)


def mean_metrics(metrics: dict[str, np.ndarray]) -> dict[str, float | None]:
    """Mean of each metric over episodes, NaN-aware (time to success over the episodes that got there)."""
    out: dict[str, float | None] = {}
    for name, values in metrics.items():
        finite = np.asarray(values, dtype=float)
        finite = finite[np.isfinite(finite)]
        out[name] = float(finite.mean()) if finite.size else None
    return out
