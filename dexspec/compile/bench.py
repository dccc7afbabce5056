"""Throughput of the batched task against a raw ``mujoco.rollout`` baseline of the same model, in one process;
``engines``: the MuJoCo Warp engine against the C engine, per world count.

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


def task_throughput(
    task,
    steps: int,
    policy: Callable[[np.ndarray], np.ndarray] | None = None,
    seed: int = 0,
    policy_std: float = float(np.exp(-0.5)),
) -> float:
    """Control steps/s of ``task.step`` (reset excluded).

    Without a policy the actions are uniform random; with one they are sampled as the NPG sampler does,
    ``policy(obs) + policy_std * N(0, 1)`` (the specs' initial log std -0.5), so both runs thrash the fingers
    into the object alike and the difference is the policy's cost, not cheaper physics.
    """
    rng = np.random.default_rng(seed)
    obs = task.reset(seed)
    shape = (steps, task.num_envs, task.action_size)
    noise = rng.uniform(-1, 1, size=shape) if policy is None else policy_std * rng.standard_normal(shape)
    start = time.perf_counter()
    for t in range(steps):
        action = noise[t] if policy is None else np.clip(policy(obs) + noise[t], -1.0, 1.0)
        obs = task.step(action).observation
    return task.num_envs * steps / (time.perf_counter() - start)


def reset_time(task, repeats: int = 20) -> float:
    """Mean seconds of one ``task.reset`` of all environments."""
    task.reset(0)
    start = time.perf_counter()
    for k in range(repeats):
        task.reset(k)
    return (time.perf_counter() - start) / repeats


def run(
    spec,
    envs: int,
    steps: int,
    threads: int = 2,
    policy_factory: Callable[[int, int], Callable[[np.ndarray], np.ndarray]] | None = None,
    repeats: int = 3,
) -> dict:
    """All figures for one spec; ``policy_factory(obs_size, act_size)`` builds the in-the-loop policy.

    The three paths are measured interleaved ``repeats`` times and each keeps its best run, so that load from
    other processes on a shared machine biases every path alike instead of whichever ran during a burst.
    """
    from dexspec.compile.sim_task import SimVectorTask

    task = SimVectorTask(spec, envs, num_threads=threads)
    policy = policy_factory(task.observation_size, task.action_size) if policy_factory is not None else None
    best = {"rollout": 0.0, "random": 0.0, "policy": 0.0}
    for k in range(repeats):
        best["rollout"] = max(best["rollout"], rollout_baseline(task, steps, threads, seed=k))
        best["random"] = max(best["random"], task_throughput(task, steps, seed=k))
        if policy is not None:
            best["policy"] = max(best["policy"], task_throughput(task, steps, policy, seed=k))
    result = {
        "spec": spec.name,
        "envs": envs,
        "steps": steps,
        "threads": threads,
        "repeats": repeats,
        "frame_skip": task.frame_skip,
        "timestep": task.control_period / task.frame_skip,
        "rollout_steps_per_s": best["rollout"],
        "random_steps_per_s": best["random"],
        "random_ratio": best["random"] / best["rollout"],
    }
    if policy is not None:
        result["policy_steps_per_s"] = best["policy"]
        result["policy_ratio"] = best["policy"] / best["rollout"]
    result["reset_ms"] = 1e3 * reset_time(task)
    task.close()
    return result


def engines(spec, worlds: list[int], steps: int, threads: int = 2, repeats: int = 3) -> dict:
    """Control steps/s of the MuJoCo Warp engine (on ``spec.sim.device``) against the C engine (``threads``
    threads), random actions, for each world count; measured interleaved, best of ``repeats`` each.

    The Warp task is built (and its graph captured) before timing, so kernel compilation is not counted; the C
    engine's figure is the same ``task_throughput`` as ``run``'s, so the ratio compares the whole batched task on
    both engines, task core and terms included.
    """
    from dexspec.compile.sim_task import SimVectorTask
    from dexspec.compile.warp_task import WarpVectorTask

    rows = []
    frame_skip = 0
    for n in worlds:
        c = SimVectorTask(spec, n, num_threads=threads)
        w = WarpVectorTask(spec, n)
        w.reset(0)
        w.step(np.zeros((n, w.action_size)))  # capture the graph before timing
        best = {"mujoco": 0.0, "warp": 0.0}
        for k in range(repeats):
            best["mujoco"] = max(best["mujoco"], task_throughput(c, steps, seed=k))
            best["warp"] = max(best["warp"], task_throughput(w, steps, seed=k))
        frame_skip = c.frame_skip
        rows.append(
            {
                "worlds": n,
                "mujoco_steps_per_s": best["mujoco"],
                "warp_steps_per_s": best["warp"],
                "warp_ratio": best["warp"] / best["mujoco"],
                "warp_warnings": w.warnings,
            }
        )
        c.close()
        w.close()
    return {
        "spec": spec.name,
        "steps": steps,
        "threads": threads,
        "repeats": repeats,
        "device": spec.sim.device,
        "frame_skip": frame_skip,
        "worlds": rows,
    }
