"""CPU time of the learner's share of one TNPG iteration on a real batch: the NPG update, the baseline refit and the
value prediction + GAE, for ``algorithm.dtype`` float64 and float32. Prints one JSON object.

CPU time (``time.process_time``, best of ``--repeats``, one torch thread as the trainer runs), not wall time: on a
shared machine wall time measures the neighbours. The batch is 150 x 40 steps of the spec's task sampled with the
initial 64x64 policy (seed 1), as `tests/runtime/test_float32.py` uses.

    python bench/bench_learner.py [--spec specs/valve_npg.yaml] [--repeats 7] [--dtypes float64 float32]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import time
from collections.abc import Callable

import torch

from dexspec.launch.tasks import make_task
from dexspec.runtime import npg
from dexspec.runtime.policy import DTYPES, GaussianMLPPolicy, ValueBaseline
from dexspec.runtime.sampler import collect
from dexspec.schema.loader import load_spec


def best_cpu_ms(fn: Callable[[], object], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        fn()
        best = min(best, time.process_time() - start)
    return round(best * 1000, 1)


def measure(spec_path: str, dtypes: list[str], repeats: int) -> dict:
    torch.set_num_threads(1)
    spec = load_spec(spec_path, [])
    alg = spec.algorithm
    n, horizon = alg.trajectories_per_iter, alg.horizon
    task = make_task(spec, n)
    torch.manual_seed(0)
    initial = GaussianMLPPolicy(task.observation_size, task.action_size, alg.policy.hidden_sizes, -0.5)
    ro = collect(task, initial, n, horizon, seed=1, deterministic=False, generator=torch.Generator().manual_seed(0))
    task.close()
    out: dict = {"spec": spec.name, "states": n * horizon, "repeats": repeats, "load_avg": os.getloadavg()[0]}
    for name in dtypes:
        dtype = DTYPES[name]
        obs = torch.from_numpy(ro.obs.reshape(n * horizon, -1)).to(dtype)
        t = torch.arange(horizon).repeat_interleave(n)
        rewards = torch.from_numpy(ro.reward).to(dtype)
        baseline = ValueBaseline(obs.shape[1], alg.value.hidden_sizes, horizon, alg.value.lr, dtype=dtype)
        adv, returns = npg.gae(rewards, baseline.predict(obs, t).reshape(horizon, n), alg.gamma, alg.gae_lambda)
        adv = (adv.reshape(-1) - adv.mean()) / adv.std()
        batch = npg.Batch(obs, torch.from_numpy(ro.act.reshape(n * horizon, -1)).to(dtype), adv)
        policy = copy.deepcopy(initial).to(dtype)
        generator = torch.Generator().manual_seed(0)

        def update(policy=policy, batch=batch, generator=generator) -> None:
            npg.npg_update(
                copy.deepcopy(policy),
                batch,
                alg.step_size,
                alg.cg_iters,
                alg.cg_damping,
                fvp_subsample=alg.fvp_subsample,
                generator=generator,
            )

        def fit(baseline=baseline, obs=obs, t=t, returns=returns, generator=generator) -> None:
            baseline.fit(obs, t, returns.reshape(-1), alg.value.epochs, alg.value.batch_size, generator)

        def predict_gae(baseline=baseline, obs=obs, t=t, rewards=rewards) -> None:
            npg.gae(rewards, baseline.predict(obs, t).reshape(horizon, n), alg.gamma, alg.gae_lambda)

        out[name] = {
            "npg_update_ms": best_cpu_ms(update, repeats),
            "baseline_fit_ms": best_cpu_ms(fit, repeats),
            "predict_gae_ms": best_cpu_ms(predict_gae, repeats),
        }
    out["load_avg_after"] = os.getloadavg()[0]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description="CPU time of the learner's share of a TNPG iteration, by dtype")
    parser.add_argument("--spec", default="specs/valve_npg.yaml")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--dtypes", nargs="+", default=["float64", "float32"], choices=sorted(DTYPES))
    args = parser.parse_args()
    print(json.dumps(measure(args.spec, args.dtypes, args.repeats)))


if __name__ == "__main__":
    main()
