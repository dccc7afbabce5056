"""What a run reports: ``summary.json`` (trained, the paper's criterion, hold, chance, provenance) and the one-line
log of each iteration. Pure bookkeeping over the trainer's counters and metric rows, kept out of the loop."""

from __future__ import annotations

from typing import Any

from dexspec import __version__
from dexspec.runtime import confirm
from dexspec.schema import Spec


def run_summary(
    spec: Spec, counters: dict[str, Any], rows: list[dict[str, Any]], spec_sha: str, finished: bool
) -> dict[str, Any]:
    trained = counters.get("trained_at")
    evals = [r for r in rows if r.get("eval_success") is not None]
    returns = [r["return_mean"] for r in rows if r.get("return_mean") is not None]
    return {
        # "trained": confirmed (runtime/confirm.py); the paper's first 10/10 is paper_criterion_at
        "trained": trained is not None,
        "iteration_trained": trained["iteration"] if trained else None,
        "env_steps_to_trained": trained["env_steps"] if trained else None,
        "wall_s_to_trained": trained["wall_s"] if trained else None,
        "robot_hours_to_trained": trained["robot_s"] / 3600 if trained else None,
        "paper_criterion_at": point_summary(counters.get("paper_criterion_at")),
        "hold_at": point_summary(counters.get("hold_at")),
        "confirmations": counters.get("confirmations", []),
        "confirmation_protocol": confirm.protocol(spec),
        "chance": counters.get("chance"),
        "final_eval_success": evals[-1]["eval_success"] if evals else None,
        "final_eval": {k[5:]: v for k, v in evals[-1].items() if k.startswith("eval_")} if evals else None,
        "final_return": returns[-1] if returns else None,
        "best_return": max(returns) if returns else None,
        "random_return": counters.get("random_return"),
        "iterations": counters["iteration"],
        "env_steps": counters["env_steps"],
        "wall_s": counters["wall_s"],
        "robot_hours": counters["robot_s"] / 3600,
        "chance_robot_hours": counters.get("chance_robot_s", 0.0) / 3600,
        "spec_name": spec.name,
        "algorithm": spec.algorithm.name,
        "seed": spec.seed,
        "spec_sha256": spec_sha,
        "dexspec_version": __version__,
        "code_version": counters.get("code_version"),
        "demo_files": counters.get("demo_files", {}),
        "finished": finished,
        "reward_terms": list(spec.reward),
    }


def point_summary(point: dict[str, Any] | None) -> dict[str, Any] | None:
    if point is None:
        return None
    return {**{k: v for k, v in point.items() if k != "robot_s"}, "robot_hours": point["robot_s"] / 3600}


def iteration_budget(spec: Spec) -> int:
    return 1 if spec.algorithm.name == "bc" else spec.algorithm.iterations


def is_done(spec: Spec, counters: dict[str, Any]) -> bool:
    """Stop at the confirmed point (``evaluation.stop_on``: trained or hold) plus ``evaluation.patience``."""
    point = counters.get("trained_at" if spec.evaluation.stop_on == "trained" else "hold_at")
    if point is None or not spec.evaluation.stop_when_trained:
        return False
    return counters["iteration"] >= point["iteration"] + spec.evaluation.patience


def log_line(row: dict[str, Any]) -> str:
    parts = [f"iter {row['iteration']}", f"steps {row.get('env_steps', 0)}"]
    if row.get("return_mean") is not None:
        parts.append(f"return {row['return_mean']:.3f}")
        parts.append(f"success {row['success_rate']:.2f}")
    if row.get("eval_success") is not None:
        parts.append(f"eval {row['eval_success']:.2f}")
    parts.append(f"wall {row.get('wall_s', 0.0):.1f}s")
    return " | ".join(parts)
