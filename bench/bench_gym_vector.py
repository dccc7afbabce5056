"""Speed of the gymnasium vector env (`DexspecVectorEnv`) as a ratio of the batched task it wraps (target >= 0.8).

Usage: python bench/bench_gym_vector.py [SPEC ...] [--envs 64] [--episodes 5] [--threads 2] [--json OUT.json]
Both paths run the same uniform-random actions for the same episodes, with a reset at every horizon (the vector
env auto-resets, the task loop calls ``reset`` itself), in this process, interleaved ``--repeats`` times, each
keeping its best run: what differs is the adapter's own cost (spaces, info dicts, auto-reset bookkeeping).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def task_steps_per_s(task, actions: np.ndarray, horizon: int, seed: int) -> float:
    start = time.perf_counter()
    for t, action in enumerate(actions):
        if t % horizon == 0:
            task.reset(seed + t)
        task.step(action)
    return actions.shape[0] * actions.shape[1] / (time.perf_counter() - start)


def vector_steps_per_s(env, actions: np.ndarray, seed: int) -> float:
    start = time.perf_counter()
    env.reset(seed=seed)
    for action in actions:
        env.step(action)
    return actions.shape[0] * actions.shape[1] / (time.perf_counter() - start)


def measure(spec, envs: int, episodes: int, threads: int = 2, repeats: int = 3) -> dict:
    """Best control steps/s of each path and their ratio (vector env / task)."""
    from dexspec.compile.gym_vector import DexspecVectorEnv
    from dexspec.compile.sim_task import SimVectorTask

    horizon = spec.algorithm.horizon
    task = SimVectorTask(spec, envs, num_threads=threads)
    # SAME_STEP: one env.step per control step, as the task loop (NEXT_STEP adds a reset-only step per episode)
    env = DexspecVectorEnv(spec, envs, num_threads=threads, autoreset_mode="SameStep")
    actions = np.random.default_rng(0).uniform(-1, 1, size=(episodes * horizon, envs, task.action_size))
    best = {"task": 0.0, "vector_env": 0.0}
    for k in range(repeats):
        best["task"] = max(best["task"], task_steps_per_s(task, actions, horizon, k))
        best["vector_env"] = max(best["vector_env"], vector_steps_per_s(env, actions, k))
    task.close()
    env.close()
    return {
        "spec": spec.name,
        "envs": envs,
        "episodes": episodes,
        "threads": threads,
        "task_steps_per_s": best["task"],
        "vector_env_steps_per_s": best["vector_env"],
        "ratio": best["vector_env"] / best["task"],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("specs", nargs="*", default=[str(ROOT / "specs" / "valve_npg.yaml")])
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = parser.parse_args(argv)

    from dexspec.schema.loader import load_spec

    results = []
    for path in args.specs:
        r = measure(load_spec(path, require_demos=False), args.envs, args.episodes, args.threads, args.repeats)
        results.append(r)
        print(
            f"{r['spec']:<20} task {r['task_steps_per_s']:8.0f}/s  gymnasium vector env "
            f"{r['vector_env_steps_per_s']:8.0f}/s  ratio {r['ratio']:.2f}"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
