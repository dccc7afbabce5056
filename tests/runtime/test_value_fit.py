"""The baseline refit without autograd computes what it computed with autograd, bit for bit: same weights, same
optimizer state, same reported loss, same training metrics."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import torch
from torch import nn

from dexspec.runtime import value_fit
from dexspec.runtime.policy import ValueBaseline
from dexspec.runtime.trainer import train
from runtime.toy_task import PointReachTask


def _fit(obs_dim, hidden, n, batch, epochs, autograd: bool, monkeypatch, zero_column: bool = False):
    with monkeypatch.context() as patch:
        if autograd:
            patch.setattr(value_fit, "layers_of", lambda net: None)
        torch.manual_seed(11)
        baseline = ValueBaseline(obs_dim, hidden, horizon=40, lr=1e-3)
        data = torch.Generator().manual_seed(2)
        obs = torch.randn(n, obs_dim, generator=data, dtype=torch.float64)
        if zero_column:  # a feature that is always 0 (last_action at t=0, a padded term): exact zero gradients
            obs[:, 0] = 0.0
        t = torch.randint(0, 40, (n,), generator=data)
        returns = torch.randn(n, generator=data, dtype=torch.float64) * 40 - 20
        generator = torch.Generator().manual_seed(5)
        losses = [baseline.fit(obs, t, returns, epochs, batch, generator) for _ in range(3)]
    return baseline, losses


@pytest.mark.parametrize(
    "obs_dim, hidden, n, batch, epochs, zero_column",
    [
        (21, [64, 64], 6000, 64, 2, False),  # valve_npg's shape; 6000 % 64 = 48: a short last minibatch
        (7, [16, 8], 203, 50, 4, True),
        (5, [32], 128, 128, 3, False),  # one hidden layer, one minibatch an epoch
    ],
)
def test_fit_without_autograd_is_bit_identical(monkeypatch, obs_dim, hidden, n, batch, epochs, zero_column):
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as the trainer runs it (tiny matrices: more threads only wait for each other)
    try:
        ours, our_losses = _fit(obs_dim, hidden, n, batch, epochs, False, monkeypatch, zero_column)
        reference, reference_losses = _fit(obs_dim, hidden, n, batch, epochs, True, monkeypatch, zero_column)
    finally:
        torch.set_num_threads(threads)
    assert our_losses == reference_losses
    for a, b in zip(ours.state_dict().values(), reference.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    assert torch.equal(ours.optimizer.exp_avg, reference.optimizer.exp_avg)
    assert torch.equal(ours.optimizer.exp_avg_sq, reference.optimizer.exp_avg_sq)


def test_a_network_other_than_linear_tanh_goes_through_autograd():
    assert value_fit.layers_of(nn.Sequential(nn.Linear(3, 4), nn.ReLU(), nn.Linear(4, 1))) is None
    assert value_fit.layers_of(nn.Sequential(nn.Linear(3, 4), nn.Tanh())) is None
    assert value_fit.layers_of(nn.Sequential(nn.Linear(3, 4), nn.Tanh(), nn.Linear(4, 1))) is not None


def _metrics(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv", newline="") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def test_training_metrics_are_identical_with_and_without_autograd(tmp_path, toy_spec, monkeypatch):
    def factory(spec, n, task=None):
        return task or PointReachTask(64)

    short = toy_spec.model_copy(update={"algorithm": toy_spec.algorithm.model_copy(update={"iterations": 4})})
    train(short, tmp_path / "ours", factory, quiet=True)
    monkeypatch.setattr(value_fit, "layers_of", lambda net: None)
    train(short, tmp_path / "autograd", factory, quiet=True)
    assert _metrics(tmp_path / "ours") == _metrics(tmp_path / "autograd")
    ours = torch.load(tmp_path / "ours" / "checkpoints" / "latest.pt", weights_only=True)
    reference = torch.load(tmp_path / "autograd" / "checkpoints" / "latest.pt", weights_only=True)
    for key in ("baseline", "policy"):
        for a, b in zip(ours[key].values(), reference[key].values(), strict=True):
            assert torch.equal(a, b), key
