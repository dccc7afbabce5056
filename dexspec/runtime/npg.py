"""Truncated natural policy gradient (TNPG) and its demo-augmented form (DAPG), top to bottom.

Read it beside the paper (Sec. V):
  (1) eta(theta) = E[sum_t gamma^t r_t]; the vanilla gradient g = E[grad log pi(a|s) A(s,a)] (REINFORCE with a
      baseline and GAE advantages);
  (2) F(theta) = E[grad log pi grad log pi^T]: never formed, we only need F v, which is the Hessian-vector product of
      the mean KL(pi_old || pi_theta) at theta_old (exactly the Gaussian's Fisher), by double autograd;
  (3) theta <- theta + alpha F^-1 g, with F^-1 g from a few conjugate-gradient iterations ("truncated");
  (4) alpha = sqrt(delta / (g^T F^-1 g)), the normalized step: a KL budget delta per update;
  (5) DAPG: g_aug = sum_{D^pi} grad log pi A + sum_{D} grad log pi w(s,a), w = lambda0 lambda1^k max_{D^pi} A,
      preconditioned by the Fisher of the on-policy samples only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch.nn.utils import parameters_to_vector

from dexspec.runtime.adam import FlatAdam
from dexspec.runtime.policy import GaussianMLPPolicy


@dataclass
class Batch:
    """On-policy samples, flattened over time and trajectories."""

    obs: torch.Tensor  # (M, obs_dim)
    act: torch.Tensor  # (M, act_dim) the sampled (unclipped) actions
    adv: torch.Tensor  # (M,) advantages


@dataclass
class Demos:
    obs: torch.Tensor
    act: torch.Tensor


@dataclass
class UpdateStats:
    step_size: float  # alpha of (4)
    kl: float  # measured mean KL(old || new) after the step
    surrogate_gain: float  # change of the on-policy surrogate
    demo_weight: float | None  # w of (5), None without demos


# ---------------------------------------------------------------- advantages


def gae(rewards: torch.Tensor, values: torch.Tensor, gamma: float, lam: float) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalized advantage estimation over (T, N) rewards and values of fixed-horizon episodes.

    The episode is cut by the horizon, not terminated: the value after the last step is bootstrapped as 0, as in
    the reference implementation, since the baseline regresses the finite-horizon return-to-go.
    Returns (advantages, returns-to-go), both (T, N).
    """
    T = rewards.shape[0]
    adv = torch.zeros_like(rewards)
    returns = torch.zeros_like(rewards)
    next_value = torch.zeros_like(rewards[0])
    running_adv = torch.zeros_like(rewards[0])
    running_ret = torch.zeros_like(rewards[0])
    for t in reversed(range(T)):
        delta = rewards[t] + gamma * next_value - values[t]
        running_adv = delta + gamma * lam * running_adv
        running_ret = rewards[t] + gamma * running_ret
        adv[t], returns[t] = running_adv, running_ret
        next_value = values[t]
    return adv, returns


# ---------------------------------------------------------------- the natural gradient pieces


def flat_grad(scalar: torch.Tensor, params: list[torch.nn.Parameter], **kwargs) -> torch.Tensor:
    grads = torch.autograd.grad(scalar, params, **kwargs)
    return torch.cat([g.reshape(-1) for g in grads])


def fisher_vector_product(
    policy: GaussianMLPPolicy, obs: torch.Tensor, damping: float
) -> Callable[[torch.Tensor], torch.Tensor]:
    """v -> (F + damping I) v, with F the Hessian of the mean KL at the current parameters (eq. 2)."""
    params = list(policy.parameters())
    with torch.no_grad():
        old_mean, old_log_std = policy(obs)
    kl = policy.kl_from(obs, old_mean, old_log_std)
    grad_kl = flat_grad(kl, params, create_graph=True)

    def fvp(v: torch.Tensor) -> torch.Tensor:
        return flat_grad(grad_kl @ v, params, retain_graph=True) + damping * v

    return fvp


def conjugate_gradient(
    matvec: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor, iters: int, tol: float = 1e-10
) -> torch.Tensor:
    """Approximately solve A x = b for symmetric positive definite A, using only products A v."""
    x = torch.zeros_like(b)
    r = b.clone()
    p = b.clone()
    rr = r @ r
    for _ in range(iters):
        Ap = matvec(p)
        alpha = rr / (p @ Ap)
        x += alpha * p
        r -= alpha * Ap
        rr_new = r @ r
        if rr_new < tol:
            break
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


def dapg_weight(iteration: int, max_advantage: float, lambda0: float, lambda1: float, variant: str) -> float:
    """w = lambda0 * lambda1^k * max A (the paper), or without max A (the public reference code)."""
    w = lambda0 * lambda1**iteration
    return w * max_advantage if variant == "paper" else w


def assign_in_place(params: list[torch.nn.Parameter], flat: torch.Tensor) -> None:
    """Copy ``flat`` into the parameters, each into its own storage.

    Not ``torch.nn.utils.vector_to_parameters``: that re-points every parameter at a slice of ``flat``, so after an
    update the weights are views at odd offsets into one buffer, while a resumed process loads them into separately
    allocated (aligned) tensors. CPU matmul kernels take different vector paths for different alignments, and the
    two processes' forwards then differ in the last bits, growing every iteration: a resume no longer reproduces the
    uninterrupted run. Copying in place keeps the storage the parameters were built (or loaded) with.
    """
    total = sum(p.numel() for p in params)
    if flat.numel() != total:
        raise ValueError(f"{flat.numel()} values for {total} parameter entries")
    offset = 0
    with torch.no_grad():
        for p in params:
            n = p.numel()
            p.copy_(flat[offset : offset + n].view_as(p))
            offset += n


def own_storage(params: list[torch.nn.Parameter]) -> None:
    """Give every parameter a freshly allocated storage of its own (undoing `FlatAdam`'s views into its buffer):
    the layout a process that loads these weights from a checkpoint has, so both compute the same bits."""
    for p in params:
        p.data = p.data.clone(memory_format=torch.contiguous_format)
        p.grad = None  # a view into the optimizer's gradient buffer


# ---------------------------------------------------------------- one update


def npg_update(
    policy: GaussianMLPPolicy,
    batch: Batch,
    step_size: float,
    cg_iters: int,
    cg_damping: float,
    demos: Demos | None = None,
    demo_weight: float = 0.0,
    fvp_subsample: float = 1.0,
    generator: torch.Generator | None = None,
) -> UpdateStats:
    """One TNPG (or DAPG, when demos are given) step on the policy's parameters, in place.

    ``fvp_subsample < 1`` estimates the Fisher matrix of (2) on that fraction of the on-policy states, drawn without
    replacement from ``generator`` (TRPO's reference code uses 10%): the CG products cost that fraction, while the
    gradient, the step normalization's KL and the reported statistics still use the whole batch.
    """
    params = list(policy.parameters())
    # The whole batch goes through the network twice: once with the graph (the gradient, and theta_old's mean and
    # log-probabilities, which are the same numbers as a separate no-grad pass), once after the step (its surrogate
    # and KL from one forward). At theta_old the ratio pi/pi_old is exactly 1, so the surrogate there is adv.mean().
    mean, log_std = policy(batch.obs)
    logp_pi = policy.log_prob_of(mean, log_std, batch.act)
    old_mean, old_log_std, old_logp = mean.detach(), log_std.detach(), logp_pi.detach()

    # Vanilla (or augmented, 5) gradient. The demo term is averaged over the joint sample, as in the reference code.
    if demos is not None and demo_weight != 0.0:
        n_pi, n_demo = batch.obs.shape[0], demos.obs.shape[0]
        logp_demo = policy.log_prob(demos.obs, demos.act)
        objective = ((torch.exp(logp_pi - old_logp) * batch.adv).sum() + (logp_demo * demo_weight).sum()) / (
            n_pi + n_demo
        )
    else:  # E[ pi/pi_old * A ]: its gradient at theta_old is the vanilla policy gradient (1).
        objective = (torch.exp(logp_pi - old_logp) * batch.adv).mean()
    g = flat_grad(objective, params)
    del mean, log_std, logp_pi, objective  # the graph

    # Natural gradient direction by CG on the on-policy Fisher (2, 3), normalized step (4).
    fisher_obs = batch.obs
    if fvp_subsample < 1.0:
        n = batch.obs.shape[0]
        keep = max(1, round(n * fvp_subsample))
        fisher_obs = batch.obs[torch.randperm(n, generator=generator)[:keep]]
    fvp = fisher_vector_product(policy, fisher_obs, cg_damping)
    direction = conjugate_gradient(fvp, g, cg_iters)
    gFg = float(g @ direction)
    alpha = (step_size / max(abs(gFg), 1e-20)) ** 0.5

    with torch.no_grad():
        before = float((torch.exp(old_logp - old_logp) * batch.adv).mean())
        theta = parameters_to_vector(params)
        assign_in_place(params, theta + alpha * direction)
        new_mean, new_log_std = policy(batch.obs)
        after = float((torch.exp(policy.log_prob_of(new_mean, new_log_std, batch.act) - old_logp) * batch.adv).mean())
        kl = float(policy.kl_of(new_mean, new_log_std, old_mean, old_log_std))
    return UpdateStats(
        step_size=alpha, kl=kl, surrogate_gain=after - before, demo_weight=demo_weight if demos is not None else None
    )


# ---------------------------------------------------------------- behaviour cloning


def behaviour_clone(
    policy: GaussianMLPPolicy,
    demos: Demos,
    epochs: int,
    lr: float,
    batch_size: int,
    generator: torch.Generator,
    log_std_from: str = "residual",
) -> float:
    """Fit the policy mean to the demo actions (MSE), then set the log std from the residual spread.

    Maximum likelihood with a learned std would collapse the std onto near-deterministic scripted demos and kill
    exploration; fitting the mean and setting the std from what the mean cannot explain keeps DAPG's RL phase
    exploring about as far as the demonstrator varied (never more than the initial std). ``log_std_from="init"``
    keeps the initial std instead, for demos that leave some joints still (one finger doing the
    work).
    Returns the final mean squared error.
    """
    optimizer = FlatAdam(list(policy.mean_net.parameters()), lr=lr)
    n = demos.obs.shape[0]
    for _ in range(epochs):
        order = torch.randperm(n, generator=generator)
        for start in range(0, n, batch_size):
            idx = order[start : start + batch_size]
            loss = ((policy.mean_net(demos.obs[idx]) - demos.act[idx]) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    own_storage(list(policy.mean_net.parameters()))  # the optimizer's views go with it: a resume's layout
    with torch.no_grad():
        residual = demos.act - policy.mean_net(demos.obs)
        if epochs > 0 and log_std_from == "residual":
            spread = residual.std(dim=0).clamp(min=1e-6).log()
            policy.log_std.copy_(torch.clamp(spread, min=policy.min_log_std, max=float(policy.log_std.max())))
        return float((residual**2).mean())
