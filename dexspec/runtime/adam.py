"""Adam on one flat parameter vector: the same arithmetic as ``torch.optim.Adam``'s CPU path, in 6 tensor ops a step.

Why not ``torch.optim.Adam``: the baseline refit takes ~190 tiny minibatch steps an iteration, and torch's optimizer
spends most of each step in Python (hooks, per-parameter loops over 6 tensors, profiler wrappers); its first
construction also imports ``torch._dynamo`` (1.5-6 s of start-up). Here the module's parameters are re-pointed into
one contiguous buffer, so a step is one ``lerp_``/``mul_``/``addcmul_``/``sqrt``/``addcdiv_`` over all of them.

The update is element for element torch's single-tensor Adam (``foreach=False``, the CPU default):
``m.lerp_(g, 1-b1); v.mul_(b2).addcmul_(g, g, 1-b2); p.addcdiv_(m, v.sqrt()/sqrt(1-b2^k) + eps, -lr/(1-b1^k))``,
so training is bit-identical to the torch optimizer it replaces (tests/runtime/test_adam.py checks it). The state
dict keeps torch's layout, so checkpoints written before this change resume.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import nn


class FlatAdam:
    """Adam over ``params``, which must be all the leaf parameters to be trained (they become views of one buffer)."""

    def __init__(self, params: list[nn.Parameter], lr: float, betas: tuple[float, float] = (0.9, 0.999), eps=1e-8):
        if not params:
            raise ValueError("FlatAdam got an empty parameter list")
        self.params = list(params)
        self.lr, self.betas, self.eps = float(lr), betas, float(eps)
        dtype = self.params[0].dtype
        self.sizes = [p.numel() for p in self.params]
        self.flat = torch.cat([p.detach().reshape(-1) for p in self.params]).to(dtype)
        self.grad = torch.zeros_like(self.flat)
        offset = 0
        for p, n in zip(self.params, self.sizes, strict=True):
            p.data = self.flat[offset : offset + n].view_as(p)
            p.grad = self.grad[offset : offset + n].view_as(p)  # autograd accumulates into these views in place
            offset += n
        self.exp_avg = torch.zeros_like(self.flat)
        self.exp_avg_sq = torch.zeros_like(self.flat)
        self.steps = 0

    def zero_grad(self) -> None:
        self.grad.zero_()

    @torch.no_grad()
    def step(self) -> None:
        beta1, beta2 = self.betas
        self.steps += 1
        self.exp_avg.lerp_(self.grad, 1 - beta1)
        self.exp_avg_sq.mul_(beta2).addcmul_(self.grad, self.grad, value=1 - beta2)
        bias_correction1 = 1 - beta1**self.steps
        bias_correction2_sqrt = (1 - beta2**self.steps) ** 0.5
        denom = (self.exp_avg_sq.sqrt() / bias_correction2_sqrt).add_(self.eps)
        self.flat.addcdiv_(self.exp_avg, denom, value=-(self.lr / bias_correction1))

    # ------------------------------------------------------------ checkpoints, in torch.optim.Adam's layout

    def state_dict(self) -> dict[str, Any]:
        state: dict[int, dict[str, torch.Tensor]] = {}
        if self.steps > 0:
            for i, (m, v) in enumerate(zip(self._split(self.exp_avg), self._split(self.exp_avg_sq), strict=True)):
                state[i] = {"step": torch.tensor(float(self.steps)), "exp_avg": m.clone(), "exp_avg_sq": v.clone()}
        group = {
            "lr": self.lr,
            "betas": self.betas,
            "eps": self.eps,
            "weight_decay": 0,
            "amsgrad": False,
            "params": list(range(len(self.params))),
        }
        return {"state": state, "param_groups": [group]}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        state = state_dict["state"]
        if not state:
            self.steps = 0
            self.exp_avg.zero_()
            self.exp_avg_sq.zero_()
            return
        if sorted(state) != list(range(len(self.params))):
            raise ValueError(f"optimizer state has {len(state)} parameter entries, the network has {len(self.params)}")
        self.steps = int(float(state[0]["step"]))
        self.exp_avg.copy_(torch.cat([state[i]["exp_avg"].reshape(-1) for i in range(len(self.params))]))
        self.exp_avg_sq.copy_(torch.cat([state[i]["exp_avg_sq"].reshape(-1) for i in range(len(self.params))]))

    def _split(self, flat: torch.Tensor) -> list[torch.Tensor]:
        return [part.view_as(p) for part, p in zip(flat.split(self.sizes), self.params, strict=True)]
