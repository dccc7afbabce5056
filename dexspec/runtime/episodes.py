"""episodes.mcap: evaluation episodes and a sample of training episodes, crash-safe across resume.

On resume the surviving messages of the killed run (up to its last complete chunk, and only those of iterations
the checkpoint covers) are copied into a fresh file, so the folder ends with one file identical in content to that
of an uninterrupted run.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from dexspec.core.mcap_io import CONFIRMATION_SCHEMA, STEP_SCHEMA, SUMMARY_SCHEMA, JsonMcapWriter, read_messages
from dexspec.runtime.sampler import Rollouts

TOPICS = {"/episode/step": STEP_SCHEMA, "/episode/summary": SUMMARY_SCHEMA, "/confirmation": CONFIRMATION_SCHEMA}


class EpisodeLog:
    def __init__(self, path: Path, reward_keys: list[str], enabled: bool = True):
        self.path = path
        self.reward_keys = reward_keys
        self.enabled = enabled
        self._writer: JsonMcapWriter | None = None
        self._episode = 0

    def start_fresh(self) -> None:
        if self.enabled:
            self._writer = JsonMcapWriter(self.path, TOPICS)

    def resume(self, iteration: int) -> None:
        """Keep what the killed run wrote for iterations <= ``iteration``; drop the rest."""
        if not self.enabled:
            return
        kept: list[tuple[str, dict]] = []
        if self.path.exists():
            kept = [(topic, m) for topic, m in read_messages(self.path) if m.get("iteration", 0) <= iteration]
        tmp = self.path.with_name(".episodes.resume.mcap")
        self._writer = JsonMcapWriter(tmp, TOPICS)
        for topic, message in kept:
            self._writer.write(topic, message, log_time_ns=_log_time(message))
        self._writer.flush()
        os.replace(tmp, self.path)
        summaries = [m["episode"] for topic, m in kept if topic == "/episode/summary"]
        self._episode = max(summaries) + 1 if summaries else 0

    def write_training(self, iteration: int, ro: Rollouts, n: int) -> None:
        for i in range(min(n, ro.reward.shape[1])):
            self._write_episode("train", iteration, ro, i)

    def write_eval(self, iteration: int, ro: Rollouts) -> None:
        for i in range(ro.reward.shape[1]):
            self._write_episode("eval", iteration, ro, i)

    def _write_episode(self, kind: str, iteration: int, ro: Rollouts, i: int) -> None:
        if self._writer is None:
            return
        e = self._episode
        self._episode += 1
        T = ro.reward.shape[0]
        for t in range(T):
            message = {
                "episode": e,
                "kind": kind,
                "iteration": iteration,
                "t": t,
                "observation": ro.obs[t, i].tolist(),
                "action": np.clip(ro.act[t, i], -1, 1).tolist(),
                "reward": float(ro.reward[t, i]),
                "reward_terms": {k: float(ro.reward_terms[t, i, j]) for j, k in enumerate(self.reward_keys)},
            }
            self._writer.write("/episode/step", message, log_time_ns=_log_time(message))
        summary = {
            "episode": e,
            "kind": kind,
            "iteration": iteration,
            "return": float(ro.reward[:, i].sum()),
            "success": bool(ro.success[i]),
            "length": T,
        }
        if ro.metrics:
            summary["metrics"] = {k: _finite(v[i]) for k, v in ro.metrics.items()}
        self._writer.write("/episode/summary", summary, log_time_ns=_log_time(summary) + T)

    def write_confirmation(self, record: dict) -> None:
        """One confirmation run's rates, intervals and mean metrics (its rollouts are too many to log each)."""
        if self._writer is None:
            return
        message = {"episode": self._episode, **record}
        self._writer.write("/confirmation", message, log_time_ns=_log_time(message) + 10**8)

    def flush(self) -> None:
        if self._writer is not None:
            self._writer.flush()

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


def _finite(value: float) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def _log_time(message: dict) -> int:
    """Deterministic timestamps (episode-major), so identical runs give byte-comparable logs."""
    return int(message["episode"]) * 10**9 + int(message.get("t", 0))
