"""Statistics over seeds: mean with a percentile-bootstrap confidence interval, median and spread.

A fixed generator seed makes `dexspec diff` print the same interval every time for the same runs (the spec language
promises same input -> same output); 10,000 resamples keep the interval's Monte-Carlo error well below the digits
printed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

BOOTSTRAP_SEED = 0
RESAMPLES = 10_000


@dataclass(frozen=True)
class Estimate:
    """Mean over ``n`` values and its bootstrap interval (``low``/``high`` None when n < 2: no spread to resample)."""

    mean: float | None
    low: float | None
    high: float | None
    n: int

    def to_dict(self) -> dict:
        return asdict(self)


def clean(values: Sequence[float | None]) -> np.ndarray:
    """Finite floats only: runs that never reached 'trained' have None for the *_to_trained metrics."""
    out = [float(v) for v in values if v is not None and np.isfinite(float(v))]
    return np.asarray(out, dtype=float)


def bootstrap_ci(
    values: Sequence[float], confidence: float = 0.95, resamples: int = RESAMPLES, seed: int = BOOTSTRAP_SEED
) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean: resample with replacement, take the central quantiles."""
    data = np.asarray(values, dtype=float)
    if data.size == 0:
        raise ValueError("bootstrap of no values")
    rng = np.random.default_rng(seed)
    means = data[rng.integers(0, data.size, size=(resamples, data.size))].mean(axis=1)
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(means, [tail, 100.0 - tail])
    return float(low), float(high)


def estimate(values: Sequence[float | None], confidence: float = 0.95) -> Estimate:
    """Mean and bootstrap CI of the finite values (None/NaN dropped)."""
    data = clean(values)
    if data.size == 0:
        return Estimate(None, None, None, 0)
    if data.size == 1:
        return Estimate(float(data[0]), None, None, 1)
    low, high = bootstrap_ci(data, confidence)
    return Estimate(float(data.mean()), low, high, int(data.size))


def intervals_overlap(a: Estimate, b: Estimate) -> bool | None:
    """Whether the two confidence intervals overlap; None when either has no interval (a single seed)."""
    if a.low is None or b.low is None or a.high is None or b.high is None:
        return None
    return a.low <= b.high and b.low <= a.high


def median_spread(values: Sequence[float | None]) -> tuple[float | None, float | None, float | None, int]:
    """Median, min and max of the finite values (the spread over seeds for the training-time table)."""
    data = clean(values)
    if data.size == 0:
        return None, None, None, 0
    return float(np.median(data)), float(data.min()), float(data.max()), int(data.size)
