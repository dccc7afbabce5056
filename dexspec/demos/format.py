"""The demonstration file DAPG reads: JSON-in-MCAP with a /demo/meta header that `dexspec validate` checks.

Scripted demos (`dexspec.demos.generate`) and kinesthetic recordings (`dexspec.hardware.record`) are both written
here, so the runtime reads one format and imports neither a simulator nor a bus.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dexspec.core.mcap_io import META_SCHEMA, STEP_SCHEMA, SUMMARY_SCHEMA, JsonMcapWriter, read_messages
from dexspec.schema import Spec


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
    writer = JsonMcapWriter(
        path, {"/demo/meta": META_SCHEMA, "/demo/step": STEP_SCHEMA, "/demo/summary": SUMMARY_SCHEMA}
    )
    writer.write(
        "/demo/meta",
        {
            "spec_name": spec.name,
            "robot": spec.robot.type,
            "object": spec.object.type,
            "observation_size": int(obs_dim),
            "action_size": int(act_dim),
            "n_demos": len(episodes),
            "control_rate": spec.robot.control_rate,
            "observation_terms": spec.observation.names,
            "source": source,
        },
        log_time_ns=0,
    )
    for e, ep in enumerate(episodes):
        base = (e + 1) * 10**9
        for t in range(len(ep.actions)):
            writer.write(
                "/demo/step",
                {
                    "episode": e,
                    "kind": "demo",
                    "iteration": 0,
                    "t": t,
                    "observation": ep.observations[t].tolist(),
                    "action": ep.actions[t].tolist(),
                    "reward": float(ep.rewards[t]) if ep.rewards is not None else 0.0,
                    "reward_terms": {},
                },
                log_time_ns=base + t,
            )
        writer.write(
            "/demo/summary",
            {
                "episode": e,
                "kind": "demo",
                "iteration": 0,
                "length": len(ep.actions),
                "success": bool(ep.success),
                "return": float(ep.rewards.sum()) if ep.rewards is not None else 0.0,
                **ep.info,
            },
            log_time_ns=base + len(ep.actions),
        )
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
        episodes.append(
            DemoEpisode(
                observations=np.array([r["observation"] for r in rows], dtype=np.float64),
                actions=np.array([r["action"] for r in rows], dtype=np.float64),
                rewards=np.array([r.get("reward", 0.0) for r in rows], dtype=np.float64),
                success=bool(summary.get("success", True)),
                info={
                    k: v
                    for k, v in summary.items()
                    if k not in ("episode", "kind", "iteration", "length", "success", "return")
                },
            )
        )
    return meta, episodes
