"""Statistics over seeds, from scipy.stats: mean with a bootstrap interval, and a two-group comparison that says how
sure it is.

Whether two bootstrap intervals over 3 seeds overlap is no test: such intervals under-cover, and "they do not
overlap" reads as a finding when the honest answer is that 3 seeds cannot tell. `compare` gives the difference of
means with a two-sample bootstrap interval and the p-value of a permutation test (exact when the group sizes allow),
and calls two groups distinguishable only when that p-value is below 0.05: with 3 seeds a side the smallest possible
two-sided p is 0.1, so the verdict is "not distinguishable at 3 vs 3 seeds" however far apart the numbers look.

A fixed generator seed makes `dexspec diff` print the same interval every time for the same runs (the spec language
promises same input -> same output); 10,000 resamples keep the interval's Monte-Carlo error well below the digits
printed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats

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
    values: Sequence[float] | np.ndarray,
    confidence: float = 0.95,
    resamples: int = RESAMPLES,
    seed: int = BOOTSTRAP_SEED,
) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean (scipy.stats.bootstrap)."""
    data = np.asarray(values, dtype=float)
    if data.size == 0:
        raise ValueError("bootstrap of no values")
    if data.size == 1 or np.ptp(data) == 0:
        return float(data[0]), float(data[0])
    res = stats.bootstrap(
        (data,), np.mean, confidence_level=confidence, n_resamples=resamples, method="percentile", rng=seed
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


@dataclass(frozen=True)
class Comparison:
    """B - A over seeds: the difference of means, its 95% bootstrap interval, a permutation test's p-value and
    the verdict in words."""

    difference: float | None
    low: float | None
    high: float | None
    p_value: float | None
    n_a: int
    n_b: int
    verdict: str

    def to_dict(self) -> dict:
        return asdict(self)


ALPHA = 0.05
EXACT_LIMIT = 10_000  # permutations enumerated exactly up to this many splits, else sampled


def compare(a: Sequence[float | None], b: Sequence[float | None], confidence: float = 0.95) -> Comparison:
    """How sure we are that group B differs from group A (finite values only; None/NaN dropped)."""
    x, y = clean(a), clean(b)
    if x.size == 0 or y.size == 0:
        return Comparison(None, None, None, None, int(x.size), int(y.size), "n/a (no values on one side)")
    diff = float(y.mean() - x.mean())
    if x.size < 2 or y.size < 2:
        return Comparison(diff, None, None, None, int(x.size), int(y.size), "n/a (needs 2 or more seeds a side)")

    def statistic(u: np.ndarray, v: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.mean(v, axis=axis) - np.mean(u, axis=axis)

    if np.ptp(x) == 0 and np.ptp(y) == 0:
        low = high = diff
        p = 1.0 if diff == 0 else float(1.0 / math.comb(x.size + y.size, x.size) * 2)
    else:
        boot = stats.bootstrap(
            (x, y), statistic, confidence_level=confidence, n_resamples=RESAMPLES, method="percentile", rng=0
        )
        low, high = float(boot.confidence_interval.low), float(boot.confidence_interval.high)
        splits = math.comb(x.size + y.size, x.size)
        perm = stats.permutation_test(
            (x, y),
            statistic,
            permutation_type="independent",
            n_resamples=np.inf if splits <= EXACT_LIMIT else RESAMPLES,  # pyright: ignore[reportArgumentType] (inf: exact)
            alternative="two-sided",
            rng=0,
        )
        p = float(perm.pvalue)
    p = min(p, 1.0)
    if p < ALPHA:
        verdict = f"B {'higher' if diff > 0 else 'lower'} (p={p:.3g})"
    else:
        verdict = f"not distinguishable at {x.size} vs {y.size} seeds (p={p:.2g})"
    return Comparison(diff, low, high, p, int(x.size), int(y.size), verdict)


def estimate(values: Sequence[float | None], confidence: float = 0.95) -> Estimate:
    """Mean and bootstrap CI of the finite values (None/NaN dropped)."""
    data = clean(values)
    if data.size == 0:
        return Estimate(None, None, None, 0)
    if data.size == 1:
        return Estimate(float(data[0]), None, None, 1)
    low, high = bootstrap_ci(data, confidence)
    return Estimate(float(data.mean()), low, high, int(data.size))


def median_spread(values: Sequence[float | None]) -> tuple[float | None, float | None, float | None, int]:
    """Median, min and max of the finite values (the spread over seeds for the training-time table)."""
    data = clean(values)
    if data.size == 0:
        return None, None, None, 0
    return float(np.median(data)), float(data.min()), float(data.max()), int(data.size)
