"""What an Optuna sweep searches and optimises: the search space read from Hydra's override grammar, the probe jobs
validated before the first trial, and a trial's objective from its seeds' summaries.

The search space is spelt as Hydra's sweeps (the grammar users already know from ``-m``): ``interval(a,b)`` a float
range (``tag(log,interval(a,b))`` on a log scale, ``int(interval(a,b))`` whole numbers), ``range(a,b[,step])`` a
stepped range, ``choice(a,b)`` or ``a,b,c`` a categorical. This module knows no Optuna: a dimension is plain data
that `dexspec.launch.search` turns into an Optuna distribution.

The objective is a summary.json field aggregated over a trial's seeds. A "to trained" field is None for a seed that
never trained; it then counts as the whole budget (env steps: iterations x trajectories_per_iter x horizon), so a
trial that trains no seed is worse than one that trains any, and a minimising study can rank them.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from dexspec.schema import Spec
from dexspec.schema.errors import Problem
from dexspec.schema.loader import SpecError
from dexspec.schema.overrides import split_text

#: The summary.json fields a search may optimise, and where a seed that never trained stands on each.
TO_TRAINED = ("env_steps_to_trained", "iteration_trained", "wall_s_to_trained", "robot_hours_to_trained")
OTHER_METRICS = ("final_return", "best_return", "final_eval_success", "env_steps", "wall_s", "robot_hours")
METRICS = TO_TRAINED + OTHER_METRICS
AGGREGATES = ("median", "mean")


@dataclass(frozen=True)
class Dimension:
    """One searched override: ``kind`` float/int (``low``..``high``, ``log``, ``step``) or categorical
    (``choices``, as Hydra spells each value)."""

    key: str  # as Hydra spells it, ++ included: the trial's override is f"{key}={value}"
    kind: str
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    step: float | None = None
    choices: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        """The parameter's name in the study (and optuna-dashboard): the spec field, without Hydra's ``+``."""
        return split_text(self.key)[1]

    def probes(self) -> list[str]:
        """Values that together reach every edge of the dimension: both bounds, or every choice."""
        if self.kind == "categorical":
            return list(self.choices)
        if self.kind == "int":
            return [str(int(self.low)), str(int(self.high))]
        return [repr(float(self.low)), repr(float(self.high))]


def split_search(overrides: Sequence[Any]) -> tuple[list[str], list[Dimension]]:
    """Parsed spec overrides -> (fixed overrides as Hydra spells them, searched dimensions)."""
    fixed: list[str] = []
    dims: list[Dimension] = []
    for o in overrides:
        if not o.is_sweep_override():
            fixed.append(f"{o.get_key_element()}={o.get_value_element_as_str()}")
            continue
        dims.append(_dimension(o))
    return fixed, dims


def _dimension(o: Any) -> Dimension:
    from hydra.core.override_parser.types import ChoiceSweep, IntervalSweep, RangeSweep

    key, value = o.get_key_element(), o.value()
    tags = set(getattr(value, "tags", ()) or ())
    if isinstance(value, ChoiceSweep):
        return Dimension(key, "categorical", choices=tuple(str(v) for v in o.sweep_string_iterator()))
    if isinstance(value, RangeSweep):
        if value.start is None or value.stop is None:
            raise SpecError([Problem("expected range(start,stop[,step])", override=o.input_line)])
        numbers = [value.start, value.stop, value.step]
        is_int = all(isinstance(n, int) for n in numbers)
        last = value.stop - value.step  # range() excludes its stop, as Python's does
        return Dimension(key, "int" if is_int else "float", value.start, last, step=value.step)
    if isinstance(value, IntervalSweep):
        low, high = value.start, value.end
        if low is None or high is None or not low < high:
            raise SpecError([Problem("expected interval(low,high) with low < high", override=o.input_line)])
        is_int = isinstance(low, int) and isinstance(high, int)
        return Dimension(key, "int" if is_int else "float", low, high, log="log" in tags)
    raise SpecError([Problem("expected interval(), range(), choice() or a,b,c", override=o.input_line)])


def probe_jobs(fixed: Sequence[str], dims: Sequence[Dimension]) -> list[list[str]]:
    """The jobs validated before the first trial: job i sets every dimension to its i-th probe value (cycling), so
    each bound and each choice is composed and checked once; a bad value fails in a second, not after trials."""
    probes = [d.probes() for d in dims]
    count = max((len(p) for p in probes), default=1)
    return [list(fixed) + [f"{d.key}={p[i % len(p)]}" for d, p in zip(dims, probes, strict=True)] for i in range(count)]


def budget(spec: Spec, metric: str) -> float:
    """Where a seed that never trained stands on a "to trained" metric: the most its run could have spent."""
    algo = spec.algorithm
    if metric == "env_steps_to_trained":
        return float(algo.iterations * algo.trajectories_per_iter * algo.horizon)
    if metric == "iteration_trained":
        return float(algo.iterations)
    raise ValueError(metric)  # wall and robot time: the run's own totals (seed_value)


def seed_value(summary: Mapping[str, Any], spec: Spec, metric: str) -> float:
    """One seed's value of ``metric``; a "to trained" metric of a seed that never trained is its budget (env steps,
    iterations) or what it spent (wall_s, robot_hours). ValueError naming the field otherwise."""
    value = summary.get(metric)
    if value is None and metric in TO_TRAINED:
        if metric in ("env_steps_to_trained", "iteration_trained"):
            return budget(spec, metric)
        value = summary.get(metric.replace("_to_trained", ""))
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"summary.json {metric}: expected a number, found {value!r}")
    return float(value)


def aggregate(values: Sequence[float], how: str) -> float:
    """The trial's objective from its seeds' values: the median (robust to one lucky seed) or the mean."""
    if not values:
        raise ValueError("a trial needs at least one seed")
    return float(statistics.median(values) if how == "median" else statistics.fmean(values))


def check_settings(metric: str, how: str, seeds: int, direction: str = "minimize") -> None:
    """The sweeper's own fields, one line each when wrong."""
    problems = []
    if direction not in ("minimize", "maximize"):
        problems.append(Problem("expected minimize or maximize", override=f"hydra.sweeper.direction={direction}"))
    if metric not in METRICS:
        problems.append(Problem(f"expected one of {', '.join(METRICS)}", override=f"hydra.sweeper.metric={metric}"))
    if how not in AGGREGATES:
        problems.append(Problem("expected median or mean", override=f"hydra.sweeper.aggregate={how}"))
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        problems.append(Problem("expected a whole number >= 1", override=f"hydra.sweeper.seeds={seeds}"))
    if problems:
        raise SpecError(problems)
