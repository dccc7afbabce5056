"""Will a spec's run fit in this machine's memory? A rough upper bound, checked at `validate` time.

`trajectories_per_iter=1e7`, `horizon=1e9` or `hidden_sizes=[1e8]` are valid integers but a run of them dies
minutes later (or takes the machine down) allocating rollout buffers or weights. The bound here is deliberately
simple and generous, so a spec that fits is never refused: one iteration's rollouts (observations, actions, per-term
rewards and the runtime's per-step bookkeeping, in float64, held in a few copies: the task's arrays, torch tensors,
the normalized copy, autograd's), the networks' activations over that batch, their weights in the copies NPG and the
optimizers keep, and the simulator's per-episode state. No numpy, no torch: it is arithmetic on the spec.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from dexspec.schema.models import Spec
from dexspec.schema.sizes import action_size, observation_size

FLOAT_BYTES = 8  # the runtime computes in float64
BATCH_COPIES = 4  # task arrays, torch tensors, normalized observations, autograd's saved inputs
STEP_EXTRA = 8  # per step besides obs/act/reward terms: log prob, value, return, advantage, done, mean, t, ...
WEIGHT_COPIES = 8  # parameters, gradients, CG vectors (x, r, p, Fvp), Adam's two moments
ACTIVATION_COPIES = 2  # forward activations kept for backward, and their gradients
SIM_ENV_BYTES = 1 << 20  # one MuJoCo episode's touched state (MjData buffer and contacts): ~0.3 MB measured
FALLBACK_AVAILABLE = 8 << 30  # when the platform does not say


@dataclass(frozen=True)
class MemoryEstimate:
    total: int
    rollouts: int
    networks: int
    simulator: int
    parameters: int  # of both networks


def _mlp_parameters(inputs: int, hidden: list[int], outputs: int) -> int:
    sizes = [inputs, *hidden, outputs]
    return sum((a + 1) * b for a, b in zip(sizes, sizes[1:], strict=False))


def estimate_memory(spec: Spec) -> MemoryEstimate:
    """Bytes a training run of ``spec`` may hold at once (an upper bound of the right order, not a measurement)."""
    alg = spec.algorithm
    obs, act, terms = observation_size(spec), action_size(spec), len(spec.reward)
    episodes = max(alg.trajectories_per_iter, spec.evaluation.rollouts)
    steps = episodes * alg.horizon
    rollouts = steps * (obs + act + terms + STEP_EXTRA) * FLOAT_BYTES * BATCH_COPIES
    policy_hidden, value_hidden = list(alg.policy.hidden_sizes), list(alg.value.hidden_sizes)
    parameters = _mlp_parameters(obs, policy_hidden, act) + _mlp_parameters(obs + 1, value_hidden, 1)
    activations = steps * (sum(policy_hidden) + sum(value_hidden)) * FLOAT_BYTES * ACTIVATION_COPIES
    networks = parameters * FLOAT_BYTES * WEIGHT_COPIES + activations
    simulator = (alg.trajectories_per_iter + spec.evaluation.rollouts) * SIM_ENV_BYTES if spec.backend == "sim" else 0
    return MemoryEstimate(rollouts + networks + simulator, rollouts, networks, simulator, parameters)


def available_memory() -> int:
    """Bytes this process may still allocate: Linux's MemAvailable, capped by a cgroup (container) limit;
    ``os.sysconf`` elsewhere; 8 GiB when neither answers."""
    found: list[int] = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                found.append(int(line.split()[1]) * 1024)
                break
    except (OSError, ValueError, IndexError):
        pass
    if not found:
        try:
            found.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (ValueError, OSError, AttributeError):
            pass
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        if limit != "max":
            used = int(Path("/sys/fs/cgroup/memory.current").read_text().strip())
            found.append(max(int(limit) - used, 0))
    except (OSError, ValueError):
        pass
    return min(found) if found else FALLBACK_AVAILABLE


def format_bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB"):
        if abs(n) < 1000 or unit == "PB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} PB"
