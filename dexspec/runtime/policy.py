"""Gaussian MLP policy and MLP value baseline, the two networks of TNPG/DAPG.

The policy's log standard deviation is a learned vector independent of the state (the paper tunes only its initial
value). The baseline also sees the time step, because episodes have a fixed horizon and the return-to-go of a state
depends on how much of the episode is left.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from dexspec.runtime import value_fit
from dexspec.runtime.adam import FlatAdam

DTYPE = torch.float64  # CG and the Fisher products are better conditioned in double; the nets are tiny
#: ``algorithm.dtype``: the precision of the learner's arithmetic (networks, advantages, NPG, baseline fit).
DTYPES = {"float64": torch.float64, "float32": torch.float32}
INIT_DTYPE = torch.float64


def mlp(sizes: list[int], activation: type[nn.Module] = nn.Tanh, dtype: torch.dtype = DTYPE) -> nn.Sequential:
    """Layers are initialized in float64 whatever ``dtype`` and then rounded to it: initialization does not depend on
    torch's global default dtype, and a float32 run starts from the float64 run's weights (the same random draws)."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1], dtype=INIT_DTYPE))
        if i < len(sizes) - 2:
            layers.append(activation())
    return nn.Sequential(*layers).to(dtype)


class GaussianMLPPolicy(nn.Module):
    """pi(a|s) = N(mu_theta(s), diag(exp(log_std))^2)."""

    def __init__(
        self,
        obs_dim: int,
        act_dim: int,
        hidden_sizes: list[int],
        init_log_std: float,
        min_log_std: float = -3.0,
        dtype: torch.dtype = DTYPE,
    ):
        super().__init__()
        self.mean_net = mlp([obs_dim, *hidden_sizes, act_dim], dtype=INIT_DTYPE)
        # Small last layer: the initial policy acts around the middle of the joint ranges.
        last = self.mean_net[-1]
        assert isinstance(last, nn.Linear)
        nn.init.uniform_(last.weight, -1e-2, 1e-2)
        nn.init.zeros_(last.bias)
        self.log_std = nn.Parameter(torch.full((act_dim,), float(init_log_std), dtype=INIT_DTYPE))
        self.min_log_std = float(min_log_std)
        self.to(dtype)

    @property
    def dtype(self) -> torch.dtype:
        return self.log_std.dtype

    def clamped_log_std(self) -> torch.Tensor:
        return torch.clamp(self.log_std, min=self.min_log_std)

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.mean_net(obs), self.clamped_log_std()

    def log_prob(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        mean, log_std = self(obs)
        return self.log_prob_of(mean, log_std, act)

    @staticmethod
    def log_prob_of(mean: torch.Tensor, log_std: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """log N(act; mean, exp(log_std)^2) from an output already computed (one forward serves several uses)."""
        z = (act - mean) / torch.exp(log_std)
        return -0.5 * (z**2).sum(-1) - log_std.sum() - 0.5 * act.shape[-1] * math.log(2 * math.pi)

    def kl_from(self, obs: torch.Tensor, old_mean: torch.Tensor, old_log_std: torch.Tensor) -> torch.Tensor:
        """Mean KL(pi_old || pi_theta) over the states; its Hessian at theta_old is the Fisher matrix."""
        mean, log_std = self(obs)
        return self.kl_of(mean, log_std, old_mean, old_log_std)

    @staticmethod
    def kl_of(
        mean: torch.Tensor, log_std: torch.Tensor, old_mean: torch.Tensor, old_log_std: torch.Tensor
    ) -> torch.Tensor:
        """Mean KL(pi_old || pi) from pi's output already computed."""
        var, old_var = torch.exp(2 * log_std), torch.exp(2 * old_log_std)
        kl = log_std - old_log_std + (old_var + (old_mean - mean) ** 2) / (2 * var) - 0.5
        return kl.sum(-1).mean()

    @torch.no_grad()
    def act(self, obs: torch.Tensor, generator: torch.Generator | None, deterministic: bool) -> torch.Tensor:
        """Actions for a batch of observations (of any float dtype: the simulator's are float64). The exploration
        noise is drawn in float64 whatever the policy's dtype, so a float32 run explores with the float64 run's
        random draws and the two differ only by the arithmetic's rounding."""
        mean, log_std = self(obs.to(self.dtype))
        if deterministic:
            return mean
        noise = torch.randn(mean.shape, generator=generator, dtype=torch.float64).to(mean.dtype)
        return mean + torch.exp(log_std) * noise


class ValueBaseline(nn.Module):
    """V(s, t): regression of the return-to-go, refitted every iteration (mjrl's MLP baseline)."""

    return_scale: torch.Tensor  # a registered buffer (saved with the weights), declared for type checkers

    def __init__(self, obs_dim: int, hidden_sizes: list[int], horizon: int, lr: float, dtype: torch.dtype = DTYPE):
        super().__init__()
        self.net = mlp([obs_dim + 1, *hidden_sizes, 1], dtype=dtype)  # in its dtype before FlatAdam views it
        self.horizon = horizon
        self.optimizer = FlatAdam(list(self.net.parameters()), lr=lr)  # torch's Adam, bit for bit, cheaper
        # Returns are regressed at unit scale; the scale is fixed at the first fit so the weights keep their meaning.
        self.register_buffer("return_scale", torch.zeros((), dtype=dtype))

    def features(self, obs: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        return torch.cat([obs, (t.to(obs.dtype) / self.horizon).unsqueeze(-1)], dim=-1)

    def forward(self, obs: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        return self.net(self.features(obs, t)).squeeze(-1)

    def fit(
        self,
        obs: torch.Tensor,
        t: torch.Tensor,
        returns: torch.Tensor,
        epochs: int,
        batch_size: int,
        generator: torch.Generator,
    ) -> float:
        """A few epochs of minibatch Adam on squared error; returns the final mean squared error.

        The steps' gradients come from `dexspec.runtime.value_fit` (autograd's numbers without its per-step cost)
        when the network is the plain Linear/Tanh stack it was built as and the optimizer `FlatAdam`, from autograd
        otherwise (a test swaps in torch's Adam).
        """
        n = obs.shape[0]
        feats = self.features(obs, t)
        if float(self.return_scale) == 0.0:
            self.return_scale.fill_(float(returns.abs().mean().clamp(min=1.0)))
        scale = self.return_scale
        target = returns / scale
        layers = value_fit.layers_of(self.net) if isinstance(self.optimizer, FlatAdam) else None
        for _ in range(epochs):
            order = torch.randperm(n, generator=generator)
            for start in range(0, n, batch_size):
                idx = order[start : start + batch_size]
                if layers is not None:
                    value_fit.step_gradients(layers, feats[idx], target[idx])
                else:
                    loss = ((self.net(feats[idx]).squeeze(-1) - target[idx]) ** 2).mean()
                    self.optimizer.zero_grad()
                    loss.backward()
                self.optimizer.step()
        with torch.no_grad():
            return float(((self.net(feats).squeeze(-1) * scale - returns) ** 2).mean())

    def predict(self, obs: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            scale = self.return_scale if float(self.return_scale) > 0 else torch.ones(())
            return self(obs, t) * scale
