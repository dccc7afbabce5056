"""The demonstration file DAPG reads: JSON-in-MCAP with a /demo/meta header that `dexspec validate` checks.

Scripted demos (`dexspec.demos.generate`) and kinesthetic recordings (`dexspec.hardware.driver.record`) are both written
here, so the runtime reads one format and imports neither a simulator nor a bus.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dexspec.core.mcap_io import META_SCHEMA, STEP_SCHEMA, SUMMARY_SCHEMA, JsonMcapWriter, read_messages
from dexspec.schema import Spec
from dexspec.schema.demo_meta import ACTION_TOLERANCE, EXPECTED_FILE, step_defect, summary_defect


@dataclass
class DemoEpisode:
    observations: np.ndarray  # (T, obs_dim)
    actions: np.ndarray  # (T, act_dim), normalized [-1, 1]
    rewards: np.ndarray | None = None  # (T,)
    success: bool = True
    info: dict[str, Any] = field(default_factory=dict)


class DemoFileError(Exception):
    """A demo file that cannot be used; the message names the file and what was expected, never its bytes."""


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


def read_demos(path: Path, *, check: bool = False) -> tuple[dict[str, Any], list[DemoEpisode]]:
    """The header and episodes of a demo file, as written. ``check=True`` (what training needs) also applies
    `check_demos`; the default reads any well-formed file back (inspection, round trips of short recordings)."""
    if not Path(path).exists():
        raise DemoFileError(f"{path}: demo file does not exist")
    meta: dict[str, Any] | None = None
    steps: dict[int, list[dict[str, Any]]] = {}
    summaries: dict[int, dict[str, Any]] = {}
    try:
        for topic, message in read_messages(Path(path)):
            if topic == "/demo/meta" and meta is None:
                meta = message
            elif topic == "/demo/step":
                steps.setdefault(_checked(path, message, step_defect)["episode"], []).append(message)
            elif topic == "/demo/summary":
                summaries[_checked(path, message, summary_defect)["episode"]] = message
    except DemoFileError:
        raise
    except Exception as error:  # noqa: BLE001
        # Not the error text: mcap's InvalidMagic quotes the file's first bytes (a password file, a key).
        from dexspec.schema.demo_meta import unreadable_reason

        raise DemoFileError(
            f"{path}: not a readable MCAP demo file ({unreadable_reason(error)}); {EXPECTED_FILE}"
        ) from None
    if meta is None:
        raise DemoFileError(f"{path}: no /demo/meta message; not a dexspec demo file")
    if not isinstance(meta, dict):
        raise DemoFileError(f"{path}: the /demo/meta message is not a JSON object; {EXPECTED_FILE}")
    episodes = []
    for e in sorted(steps, key=str):
        rows = sorted(steps[e], key=lambda m: m["t"])
        summary = summaries.get(e, {})
        try:
            observations = np.array([r["observation"] for r in rows], dtype=np.float64)
            actions = np.array([r["action"] for r in rows], dtype=np.float64)
            rewards = np.array([r.get("reward", 0.0) for r in rows], dtype=np.float64)
        except (KeyError, TypeError, ValueError, OverflowError):  # OverflowError: a JSON integer such as 10**400
            raise DemoFileError(
                f"{path}: episode {e} has steps without equal-length numeric observation and action lists"
            ) from None
        episodes.append(
            DemoEpisode(
                observations=observations,
                actions=actions,
                rewards=rewards,
                success=bool(summary.get("success", True)),
                info={
                    k: v
                    for k, v in summary.items()
                    if k not in ("episode", "kind", "iteration", "length", "success", "return")
                },
            )
        )
    if check:
        check_demos(path, meta, episodes)
    return meta, episodes


def _checked(path: Path, message: Any, defect_of: Callable[[Any], str | None]) -> dict[str, Any]:
    """``message`` if it is a usable step or summary (`schema.demo_meta.step_defect`), else `DemoFileError`."""
    defect = defect_of(message)
    if defect is not None:
        raise DemoFileError(f"{path}: holds {defect}; {EXPECTED_FILE}")
    return message


def check_demos(
    path: Path | str,
    meta: dict[str, Any],
    episodes: list[DemoEpisode],
    observation_size: int | None = None,
    action_size: int | None = None,
) -> None:
    """Raise `DemoFileError` for demos training must not start from: none at all, wrong vector sizes (the
    header's, or the task's when given), NaN/Inf anywhere, actions outside [-1, 1], no successful episode.

    The same rules `dexspec validate` applies (``schema.demo_meta.scan_demo_contents``), on the loaded arrays.
    """
    obs_dim = int(observation_size if observation_size is not None else meta.get("observation_size", -1))
    act_dim = int(action_size if action_size is not None else meta.get("action_size", -1))
    if not episodes:
        raise DemoFileError(f"{path}: holds a header but no demo steps; expected the demos (`dexspec demos generate`)")
    for e, ep in enumerate(episodes):
        if ep.observations.ndim != 2 or ep.observations.shape[1] != obs_dim:
            raise DemoFileError(
                f"{path}: episode {e} has observations of shape {ep.observations.shape}, expected (steps, {obs_dim})"
            )
        if ep.actions.ndim != 2 or ep.actions.shape[1] != act_dim:
            raise DemoFileError(
                f"{path}: episode {e} has actions of shape {ep.actions.shape}, expected (steps, {act_dim})"
            )
        for what, values in (("observations", ep.observations), ("actions", ep.actions)):
            bad = ~np.isfinite(values).all(axis=1)
            if bad.any():
                raise DemoFileError(
                    f"{path}: episode {e} has non-finite {what} (NaN or Inf) at {int(bad.sum())} step(s), first "
                    f"step {int(np.argmax(bad))}; expected finite values"
                )
        outside = (np.abs(ep.actions) > 1 + ACTION_TOLERANCE).any(axis=1)
        if outside.any():
            raise DemoFileError(
                f"{path}: episode {e} has actions outside [-1, 1] at {int(outside.sum())} step(s), first step "
                f"{int(np.argmax(outside))}; expected normalized actions"
            )
    if not any(ep.success for ep in episodes):
        raise DemoFileError(
            f"{path}: none of the {len(episodes)} demos succeeded; expected demonstrations that reach the goal"
        )
