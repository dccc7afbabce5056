"""Scripted demonstrations in simulation: DAPG's 20 demos without a robot, and the scripted controller as a policy.

The paper collects 20 kinesthetic demos a task; without a robot we generate them with hand-written, deliberately
slow controllers (`dexspec.demos.scripted`) from the spec's initial-state distribution, and keep only successful
episodes (`dexspec demos generate`). The same file format holds demos recorded on hardware (`dexspec demos record`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dexspec.compile.sim_task import SimVectorTask
from dexspec.demos.format import DemoEpisode, DemoFileError
from dexspec.demos.scripted import ScriptedController, make_scripted_controller
from dexspec.schema import Spec


def generate_demos(
    spec: Spec,
    n: int,
    seed: int = 0,
    execution_noise: float = 0.1,
    max_attempts_factor: int = 4,
    horizon: int | None = None,
    controller: ScriptedController | None = None,
    demonstrator: str | None = None,
) -> list[DemoEpisode]:
    """Roll the task's scripted controller (or ``controller``) from the spec's initial states; keep the first ``n``
    successes.

    ``controller``: any batched ``reset(seed)`` / ``act(obs (N, obs), t)`` demonstrator, e.g. a trained run's
    deterministic policy built by the CLI (this layer imports no torch); ``demonstrator`` names it in the refusal.

    ``horizon`` (control steps, default the spec's) may be longer than the learner's: the paper's kinesthetic demos
    are "slow and suboptimal", and on the faithful claw the gait needs up to 40 steps to bring a valve started at
    -15 to -45 deg within 20 deg of the goal. Behaviour cloning and DAPG's demo term use (state, action) pairs, so a
    longer demo teaches the same task; success is the spec's criterion over the demo's own length.

    The executed action is the controller's plus Gaussian noise (std ``execution_noise``), and the recorded label is
    the controller's own action: a person's demonstrations never repeat exactly, and twenty identical episodes
    would teach behaviour cloning one trajectory with no idea how to recover from a small deviation (noise
    injection in the style of DART).
    """
    horizon = horizon or spec.algorithm.horizon
    task = SimVectorTask(spec, num_envs=n)
    controller = controller or make_scripted_controller(spec)
    kept: list[DemoEpisode] = []
    noise_rng = np.random.default_rng(seed)
    try:
        for attempt in range(max_attempts_factor):
            obs = task.reset(seed=seed * 7919 + attempt)
            controller.reset(seed=seed * 7919 + attempt)
            obs_buf = np.empty((horizon, task.num_envs, task.observation_size))
            act_buf = np.empty((horizon, task.num_envs, task.action_size))
            rew_buf = np.empty((horizon, task.num_envs))
            sig_buf = np.empty((horizon, task.num_envs))
            for t in range(horizon):
                obs_buf[t] = obs
                action = np.clip(controller.act(obs, t), -1.0, 1.0)
                act_buf[t] = action
                executed = action + execution_noise * noise_rng.standard_normal(action.shape)
                step = task.step(np.clip(executed, -1.0, 1.0))
                obs, rew_buf[t], sig_buf[t] = step.observation, step.reward, step.success_signal
            success = task.episode_success(sig_buf)
            for i in np.flatnonzero(success):
                kept.append(
                    DemoEpisode(
                        obs_buf[:, i].copy(), act_buf[:, i].copy(), rew_buf[:, i].copy(), True, {"attempt": attempt}
                    )
                )
            if len(kept) >= n:
                return kept[:n]
    finally:
        task.close()
    who = demonstrator or f"the scripted controller of {spec.name}"
    raise DemoFileError(f"{who} succeeded in only {len(kept)} of {n * max_attempts_factor} episodes; need {n}")


def scripted_policy(spec: Spec) -> Callable[[np.ndarray, int], np.ndarray]:
    """The spec's scripted controller as an ``act_fn(obs, t)`` for ``dexspec.compile.render``."""
    controller = make_scripted_controller(spec)

    def act(obs: np.ndarray, t: int) -> np.ndarray:
        if t == 0:  # a new episode
            controller.reset(spec.seed)
        return controller.act(np.asarray(obs)[None, :], t)[0]

    return act
