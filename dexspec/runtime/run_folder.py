"""Files of a run folder (see RUN_FOLDER.md): atomic writes, checkpoints, metrics rows, resume bookkeeping.

Every file that a reader may open while training runs, or that a resume depends on, is written to a temporary
file and renamed into place, so a kill at any instant leaves either the old or the new version, never half of one.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
from pathlib import Path
from typing import Any

import torch
import yaml

from dexspec.schema import Spec

METRIC_COLUMNS = [
    "iteration",
    "env_steps",
    "wall_s",
    "robot_s",
    "return_mean",
    "return_std",
    "return_min",
    "return_max",
    "success_rate",
    "eval_success",
    "eval_return",
    # the evaluation rollouts' task metrics (dexspec.core.metrics), means over the rollouts
    "eval_hold",
    "eval_final_error",
    "eval_min_error",
    "eval_final_opening",
    "eval_max_opening",
    "eval_time_to_success",
    "eval_peak_object_speed",
    "eval_joint_limit_steps",
    "eval_joint_speed_steps",
    # the confirmation run, where a full pass of the evaluation triggered one (dexspec.runtime.confirm)
    "confirm_success",
    "confirm_low",
    "confirm_hold",
    "confirm_hold_low",
    "policy_std",
    "kl",
    "step_size",
    "value_loss",
    "demo_weight",
]


class RunFolderError(Exception):
    """A run folder that cannot be used as asked (corrupted checkpoint, resume without a run, ...)."""


def atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def spec_to_yaml(spec: Spec) -> str:
    return yaml.safe_dump(spec.model_dump(mode="json"), sort_keys=False)


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


class RunFolder:
    def __init__(self, root: Path, reward_keys: list[str]):
        self.root = root
        self.checkpoints = root / "checkpoints"
        self.reward_keys = reward_keys
        self.columns = METRIC_COLUMNS + [f"reward.{k}" for k in reward_keys]

    @property
    def checkpoint_path(self) -> Path:
        return self.checkpoints / "latest.pt"

    def has_checkpoint(self) -> bool:
        return self.checkpoint_path.exists()

    # -------------------------------------------------------------- spec and summary

    def write_spec(self, spec: Spec) -> str:
        text = spec_to_yaml(spec)
        self.root.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.root / "spec.yaml", text)
        return sha256_text(text)

    def write_summary(self, summary: dict[str, Any]) -> None:
        atomic_write_text(self.root / "summary.json", json.dumps(summary, indent=2) + "\n")

    # -------------------------------------------------------------- metrics

    def write_metrics(self, rows: list[dict[str, Any]]) -> None:
        """Rewrite metrics.csv with all rows so far (small: one row per iteration), atomically."""
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=self.columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _fmt(row.get(k)) for k in self.columns})
        atomic_write_text(self.root / "metrics.csv", buffer.getvalue())

    def log_line(self, line: str) -> None:
        with open(self.root / "train.log", "a") as f:
            f.write(line + "\n")

    # -------------------------------------------------------------- checkpoints

    def save_checkpoint(self, state: dict[str, Any]) -> None:
        self.checkpoints.mkdir(parents=True, exist_ok=True)
        buffer = io.BytesIO()
        torch.save(state, buffer)
        atomic_write_bytes(self.checkpoint_path, buffer.getvalue())

    def load_checkpoint(self) -> dict[str, Any]:
        path = self.checkpoint_path
        if not path.exists():
            raise RunFolderError(f"{self.root}: no checkpoint to resume from ({path} does not exist)")
        try:
            state = torch.load(path, map_location="cpu", weights_only=False)
        except Exception as error:  # noqa: BLE001 - any unpickling failure means the same thing to the user
            raise RunFolderError(
                f"{path}: checkpoint is corrupted or not a dexspec checkpoint ({type(error).__name__}: {error}). "
                "Delete the checkpoints/ folder to start over, or restore it from a backup."
            ) from None
        if not isinstance(state, dict) or "iteration" not in state or "policy" not in state:
            raise RunFolderError(f"{path}: not a dexspec checkpoint (missing iteration/policy state)")
        return state


def _fmt(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.10g}"
    return value
