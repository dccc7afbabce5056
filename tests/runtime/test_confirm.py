"""The confirmation protocol: Wilson intervals, seeds disjoint from training, and a lucky pass is not "trained"."""

from __future__ import annotations

import numpy as np
import pytest

from dexspec.core.task import StepResult
from dexspec.runtime import confirm
from dexspec.runtime.trainer import train


@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [  # Wilson score intervals, 95%: Newcombe (1998) table I and the closed form
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (10, 10, 0.7225, 1.0),
        (100, 100, 0.9630, 1.0),
    ],
)
def test_wilson_interval_matches_known_values(k, n, low, high):
    lo, hi = confirm.wilson(k, n)
    assert lo == pytest.approx(low, abs=2e-4) and hi == pytest.approx(high, abs=2e-4)


def test_ten_out_of_ten_is_far_from_confirming_ninety_percent():
    assert confirm.wilson(10, 10)[0] < 0.9 <= confirm.wilson(97, 100)[0]


@pytest.mark.parametrize("spec_seed", [0, 1, 2, 5, 19, 123, 99_999])
def test_confirmation_seeds_are_disjoint_from_training_and_evaluation_seeds(spec_seed):
    iterations, n_traj, num_envs = 500, 150, 150
    used: set[int] = set()
    for k in range(1, iterations + 1):
        used |= confirm.reset_seeds(confirm.train_base(spec_seed, k), n_traj, num_envs)
        used |= confirm.reset_seeds(confirm.eval_base(spec_seed, k), 10, 10)
    used |= confirm.reset_seeds(confirm.random_baseline_base(spec_seed), 50, num_envs)
    # the training seeds of every other seed a study may run, too
    for other in range(20):
        used |= confirm.reset_seeds(confirm.train_base(other, 1), n_traj, num_envs)
    confirmation: set[int] = set()
    for k in range(0, iterations + 1):
        confirmation |= confirm.reset_seeds(confirm.confirm_base(spec_seed, k), 100, 8)
    assert not used & confirmation
    assert len(confirmation) == (iterations + 1) * 13  # and no two confirmations share starts


class CoinTask:
    """Each episode succeeds with probability 0.8, whatever the policy: a 4/4 evaluation pass is pure luck."""

    observation_names = ("x",)
    reward_term_names = ("r",)

    def __init__(self, num_envs: int, p: float = 0.8):
        self.p = p
        self.num_envs, self.observation_size, self.action_size = num_envs, 1, 1
        self.control_period, self.reset_duration = 0.1, 0.0
        self.rng = np.random.default_rng(0)
        self.lucky = np.zeros(num_envs, bool)

    def reset(self, seed: int, init_angle=None) -> np.ndarray:
        self.rng = np.random.default_rng(seed)
        self.lucky = self.rng.random(self.num_envs) < self.p
        return np.zeros((self.num_envs, 1))

    def step(self, action: np.ndarray) -> StepResult:
        signal = np.where(self.lucky, 0.0, 1.0)
        return StepResult(np.zeros((self.num_envs, 1)), -signal, -signal[:, None], signal)

    def episode_success(self, signals: np.ndarray) -> np.ndarray:
        return (np.asarray(signals) < 0.2).mean(axis=0) >= 0.2

    def set_noise(self, observation: float, action: float) -> None:
        pass

    def close(self) -> None:
        pass


def test_a_lucky_evaluation_pass_is_the_paper_criterion_but_not_trained(tmp_path, toy_spec):
    spec = toy_spec.model_copy(
        update={
            "evaluation": toy_spec.evaluation.model_copy(update={"every": 1, "stop_when_trained": True}),
            "algorithm": toy_spec.algorithm.model_copy(update={"iterations": 20, "trajectories_per_iter": 8}),
        }
    )
    summary = train(spec, tmp_path / "run", lambda s, n: CoinTask(n), quiet=True)
    assert summary["paper_criterion_at"] is not None  # 0.8^4 = 41% per evaluation: some 4/4 happens
    assert not summary["trained"]  # 100 fresh rollouts show ~80%, Wilson lower bound ~0.7 < 0.9
    assert summary["iterations"] == 20  # a failed confirmation does not stop training
    rates = [c["success"] for c in summary["confirmations"]]
    assert rates and all(0.65 < r < 0.92 for r in rates)
    assert summary["chance"]["random"]["success"] == pytest.approx(0.8, abs=0.1)
    assert not summary["chance"]["random"]["trained"] and not summary["chance"]["initial"]["trained"]


def test_a_confirmed_pass_is_trained_stops_the_run_and_keeps_the_confirmed_policy(tmp_path, toy_spec):
    spec = toy_spec.model_copy(
        update={
            "evaluation": toy_spec.evaluation.model_copy(update={"every": 1, "stop_when_trained": True}),
            "algorithm": toy_spec.algorithm.model_copy(update={"iterations": 20, "trajectories_per_iter": 8}),
        }
    )
    summary = train(spec, tmp_path / "run", lambda s, n: CoinTask(n, p=1.0), quiet=True)
    assert summary["trained"] and summary["iteration_trained"] == 1 and summary["iterations"] == 1
    assert summary["paper_criterion_at"]["iteration"] == 1
    (only,) = summary["confirmations"]
    assert only["success"] == 1.0 and only["success_low"] > 0.96 and only["rollouts"] == 100
    # the confirmation's 100 rollouts are robot time, not training samples
    assert summary["env_steps_to_trained"] == 8 * 10
    assert summary["robot_hours_to_trained"] * 3600 == pytest.approx((8 + 4 + 100) * 10 * 0.1)
    assert (tmp_path / "run" / "checkpoints" / "trained.pt").exists()
    assert summary["confirmation_protocol"]["rollouts"] == 100 and summary["code_version"]["version"]
