"""Chance is never "trained": random actions, the initial policy and a policy after 2 iterations, 20 seeds each, on
the valve, the box and the door (real simulation, small batches, the specs' own horizons and success criteria)."""

from __future__ import annotations

import pytest
from conftest import SPECS

from dexspec.launch.tasks import make_task
from dexspec.runtime.trainer import train
from dexspec.schema.loader import load_spec

SMALL = [
    "algorithm.iterations=2",
    "algorithm.trajectories_per_iter=10",
    "evaluation.rollouts=10",
    "evaluation.every=1",
    "++evaluation.confirm_rollouts=40",
    "++evaluation.stop_when_trained=false",
    "++logging.mcap=false",
]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["valve_npg", "box_npg", "door_npg"])
def test_random_initial_and_two_iteration_policies_are_never_trained(tmp_path, name):
    chance_rates = []
    for seed in range(20):
        spec = load_spec(SPECS / f"{name}.yaml", [*SMALL, f"seed={seed}"])
        summary = train(spec, tmp_path / f"s{seed}", make_task, quiet=True)
        assert not summary["trained"], f"{name} seed {seed}: trained after 2 iterations"
        assert summary["hold_at"] is None, f"{name} seed {seed}: holds after 2 iterations"
        for policy in ("random", "initial"):
            assert not summary["chance"][policy]["trained"], f"{name} seed {seed}: the {policy} policy is trained"
        chance_rates.append(summary["chance"]["random"]["success"])
    assert max(chance_rates) < 0.9
