"""Demonstrations: the MCAP format DAPG reads, and generation from the compiler's scripted controllers.

The paper collects 20 kinesthetic demos a task; without a robot we generate them with hand-written, deliberately
slow controllers (`dexspec.compile.scripted`) from the spec's initial-state distribution, and keep only successful
episodes. The same file format holds demos recorded on hardware (`dexspec demos record`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..schema import Spec
from .mcap_io import META_SCHEMA, STEP_SCHEMA, SUMMARY_SCHEMA, JsonMcapWriter, read_messages


@dataclass
class DemoEpisode:
    observations: np.ndarray  # (T, obs_dim)
    actions: np.ndarray  # (T, act_dim), normalized [-1, 1]
    rewards: np.ndarray | None = None  # (T,)
    success: bool = True
    info: dict[str, Any] = field(default_factory=dict)


class DemoFileError(Exception):
    pass


def write_demos(path: Path, spec: Spec, episodes: list[DemoEpisode], source: str) -> None:
    """Write episodes with a /demo/meta header that `dexspec validate` checks against a spec's dimensions."""
    if not episodes:
        raise DemoFileError("no demo episodes to write")
    obs_dim, act_dim = episodes[0].observations.shape[1], episodes[0].actions.shape[1]
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = JsonMcapWriter(path, {"/demo/meta": META_SCHEMA, "/demo/step": STEP_SCHEMA,
                                   "/demo/summary": SUMMARY_SCHEMA})
    writer.write("/demo/meta", {
        "spec_name": spec.name, "robot": spec.robot.type, "object": spec.object.type,
        "observation_size": int(obs_dim), "action_size": int(act_dim), "n_demos": len(episodes),
        "control_rate": spec.robot.control_rate, "observation_terms": spec.observation.names, "source": source,
    }, log_time_ns=0)
    for e, ep in enumerate(episodes):
        base = (e + 1) * 10**9
        for t in range(len(ep.actions)):
            writer.write("/demo/step", {
                "episode": e, "kind": "demo", "iteration": 0, "t": t,
                "observation": ep.observations[t].tolist(), "action": ep.actions[t].tolist(),
                "reward": float(ep.rewards[t]) if ep.rewards is not None else 0.0, "reward_terms": {},
            }, log_time_ns=base + t)
        writer.write("/demo/summary", {
            "episode": e, "kind": "demo", "iteration": 0, "length": len(ep.actions), "success": bool(ep.success),
            "return": float(ep.rewards.sum()) if ep.rewards is not None else 0.0, **ep.info,
        }, log_time_ns=base + len(ep.actions))
    writer.close()


def read_demos(path: Path) -> tuple[dict[str, Any], list[DemoEpisode]]:
    if not Path(path).exists():
        raise DemoFileError(f"{path}: demo file does not exist")
    meta: dict[str, Any] | None = None
    steps: dict[int, list[dict[str, Any]]] = {}
    summaries: dict[int, dict[str, Any]] = {}
    try:
        for topic, message in read_messages(Path(path)):
            if topic == "/demo/meta":
                meta = message
            elif topic == "/demo/step":
                steps.setdefault(message["episode"], []).append(message)
            elif topic == "/demo/summary":
                summaries[message["episode"]] = message
    except Exception as error:  # noqa: BLE001
        raise DemoFileError(f"{path}: not a readable MCAP demo file ({error})") from None
    if meta is None:
        raise DemoFileError(f"{path}: no /demo/meta message; not a dexspec demo file")
    episodes = []
    for e in sorted(steps):
        rows = sorted(steps[e], key=lambda m: m["t"])
        summary = summaries.get(e, {})
        episodes.append(DemoEpisode(
            observations=np.array([r["observation"] for r in rows], dtype=np.float64),
            actions=np.array([r["action"] for r in rows], dtype=np.float64),
            rewards=np.array([r.get("reward", 0.0) for r in rows], dtype=np.float64),
            success=bool(summary.get("success", True)),
            info={k: v for k, v in summary.items() if k not in ("episode", "kind", "iteration", "length", "success",
                                                                 "return")},
        ))
    return meta, episodes


def generate_demos(spec: Spec, n: int, seed: int = 0, execution_noise: float = 0.1,
                   max_attempts_factor: int = 4) -> list[DemoEpisode]:
    """Roll the task's scripted controller from the spec's initial states; keep the first ``n`` successes.

    The executed action is the controller's plus Gaussian noise (std ``execution_noise``), and the recorded label is
    the controller's own action: a person's demonstrations never repeat exactly, and twenty identical episodes
    would teach behaviour cloning one trajectory with no idea how to recover from a small deviation (noise
    injection in the style of DART).
    """
    from ..compile import make_task
    from ..compile.scripted import make_scripted_controller

    horizon = spec.algorithm.horizon
    task = make_task(spec, num_envs=n)
    controller = make_scripted_controller(spec)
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
                kept.append(DemoEpisode(obs_buf[:, i].copy(), act_buf[:, i].copy(), rew_buf[:, i].copy(), True,
                                        {"attempt": attempt}))
            if len(kept) >= n:
                return kept[:n]
    finally:
        task.close()
    raise DemoFileError(
        f"the scripted controller of {spec.name} succeeded in only {len(kept)} of {n * max_attempts_factor} "
        f"episodes; need {n}"
    )
