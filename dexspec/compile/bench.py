"""Throughput of the batched task against a raw ``mujoco.rollout`` baseline of the same model, in one process.

Kept torch-free: a policy is any callable ``(N, obs) -> (N, act)``; the CLI (``dexspec bench``) and
``bench/bench_sim.py`` pass a torch MLP. Figures are control steps per second (one control step = ``frame_skip``
physics steps of one environment); ratios compare paths measured back to back on the same machine.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def rollout_baseline(task, steps: int, threads: int = 2, seed: int = 0) -> float:
    """Control steps/s of ``mujoco.rollout`` stepping the task's model open loop, random controls held per step."""
    import mujoco
    import mujoco.rollout

    m = task.model
    n = task.num_envs
    rng = np.random.default_rng(seed)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    ctrl = rng.uniform(lo, hi, size=(n, steps, m.nu))
    control = np.repeat(ctrl, task.frame_skip, axis=1)
    data = [mujoco.MjData(m) for _ in range(threads)]
    d = mujoco.MjData(m)
    d.qpos[:] = task._qpos[0]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)
    initial = np.tile(state0, (n, 1))
    nstep = steps * task.frame_skip
    out = np.empty((n, nstep, state0.size))
    with mujoco.rollout.Rollout(nthread=threads) as pool:
        pool.rollout(m, data, initial, control[:, :2], nstep=2, state=out[:, :2])  # warm up
        start = time.perf_counter()
        pool.rollout(m, data, initial, control, nstep=nstep, state=out)
        elapsed = time.perf_counter() - start
    return n * steps / elapsed


def task_throughput(task, steps: int, policy: Callable[[np.ndarray], np.ndarray] | None = None,
                    seed: int = 0) -> float:
    """Control steps/s of ``task.step`` (reset excluded), random actions or ``policy(observation)``."""
    rng = np.random.default_rng(seed)
    obs = task.reset(seed)
    actions = rng.uniform(-1, 1, size=(steps, task.num_envs, task.action_size))
    start = time.perf_counter()
    for t in range(steps):
        obs = task.step(actions[t] if policy is None else policy(obs)).observation
    return task.num_envs * steps / (time.perf_counter() - start)


def reset_time(task, repeats: int = 20) -> float:
    """Mean seconds of one ``task.reset`` of all environments."""
    task.reset(0)
    start = time.perf_counter()
    for k in range(repeats):
        task.reset(k)
    return (time.perf_counter() - start) / repeats


def run(spec, envs: int, steps: int, threads: int = 2,
        policy_factory: Callable[[int, int], Callable[[np.ndarray], np.ndarray]] | None = None) -> dict:
    """All figures for one spec; ``policy_factory(obs_size, act_size)`` builds the in-the-loop policy."""
    from . import make_task

    task = make_task(spec, envs, num_threads=threads)
    result = {
        "spec": spec.name,
        "envs": envs,
        "steps": steps,
        "threads": threads,
        "frame_skip": task.frame_skip,
        "timestep": task.control_period / task.frame_skip,
        "rollout_steps_per_s": rollout_baseline(task, steps, threads),
        "random_steps_per_s": task_throughput(task, steps),
    }
    result["random_ratio"] = result["random_steps_per_s"] / result["rollout_steps_per_s"]
    if policy_factory is not None:
        policy = policy_factory(task.observation_size, task.action_size)
        result["policy_steps_per_s"] = task_throughput(task, steps, policy)
        result["policy_ratio"] = result["policy_steps_per_s"] / result["rollout_steps_per_s"]
    result["reset_ms"] = 1e3 * reset_time(task)
    task.close()
    return result
