"""The training loop on a numpy task: learning, run-folder contents, determinism, resume, clear errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from dexspec.core.mcap_io import read_messages
from dexspec.core.task import TaskError
from dexspec.runtime.run_folder import RunFolderError
from dexspec.runtime.trainer import train
from runtime.toy_task import PointReachTask


def metrics(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv") as f:
        return list(csv.DictReader(f))


def without_time(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


@pytest.mark.slow
def test_npg_improves_return_in_a_few_iterations(tmp_path, toy_spec):
    summary = train(toy_spec, tmp_path / "run", (lambda s, n, t=PointReachTask(64): t), quiet=True)
    rows = metrics(tmp_path / "run")
    assert len(rows) == 14 and summary["iterations"] == 14
    first, last = float(rows[0]["return_mean"]), float(rows[-1]["return_mean"])
    assert last > first + 0.3 * abs(first)  # the point learns to move towards the goal
    # some evaluation had every deterministic rollout succeed: the paper's criterion, kept as its own field
    paper = summary["paper_criterion_at"]
    assert paper is not None and paper["env_steps"] == paper["iteration"] * 64 * 10
    # ... but that 4/4 was luck: the 100 fresh confirmation rollouts do not bear it out, so the run is not trained
    assert summary["confirmations"] and summary["confirmations"][0]["iteration"] == paper["iteration"]
    assert all(c["success_low"] < 0.9 for c in summary["confirmations"])
    assert not summary["trained"] and summary["env_steps_to_trained"] is None


@pytest.mark.slow
def test_run_folder_has_every_promised_file(tmp_path, toy_spec):
    run = tmp_path / "run"
    train(toy_spec, run, (lambda s, n, t=PointReachTask(64): t), quiet=True)
    for name in ("spec.yaml", "metrics.csv", "summary.json", "episodes.mcap", "checkpoints/latest.pt", "train.log"):
        assert (run / name).exists(), name
    summary = json.loads((run / "summary.json").read_text())
    for key in (
        "trained",
        "env_steps_to_trained",
        "wall_s_to_trained",
        "robot_hours_to_trained",
        "final_eval_success",
        "iterations",
        "spec_sha256",
        "dexspec_version",
        "random_return",
    ):
        assert key in summary
    header = metrics(run)[0].keys()
    assert "reward.distance" in header and "eval_success" in header and "kl" in header
    messages = list(read_messages(run / "episodes.mcap"))
    kinds = {m["kind"] for topic, m in messages if topic == "/episode/summary"}
    assert kinds == {"eval", "train"}
    evals = [m for topic, m in messages if topic == "/episode/summary" and m["kind"] == "eval"]
    assert len(evals) == 7 * 4  # 7 evaluations (every 2 of 14 iterations) x 4 rollouts


@pytest.mark.slow
def test_same_seed_same_metrics(tmp_path, toy_spec):
    train(toy_spec, tmp_path / "a", (lambda s, n, t=PointReachTask(64): t), quiet=True)
    train(toy_spec, tmp_path / "b", (lambda s, n, t=PointReachTask(64): t), quiet=True)
    assert without_time(metrics(tmp_path / "a")) == without_time(metrics(tmp_path / "b"))


class FailingAfter(PointReachTask):
    """The toy task, failing (like a robot stop) in its ``fail_at``-th step: a run interrupted mid-iteration."""

    def __init__(self, num_envs: int, fail_at: int):
        super().__init__(num_envs)
        self.steps, self.fail_at = 0, fail_at

    def step(self, action):
        self.steps += 1
        if self.steps == self.fail_at:
            raise TaskError("the robot stopped")
        return super().step(action)


@pytest.mark.slow
def test_resume_continues_to_identical_metrics(tmp_path, toy_spec):
    full = tmp_path / "full"
    train(toy_spec, full, (lambda s, n, t=PointReachTask(64): t), quiet=True)
    part = tmp_path / "part"
    horizon = toy_spec.algorithm.horizon
    # random baseline + 5 iterations (training, and evaluation every 2nd) + half of the 6th iteration's rollouts
    fail_at = horizon * (1 + 5 + 2) + horizon // 2
    with pytest.raises(TaskError):
        train(toy_spec, part, (lambda s, n, t=FailingAfter(64, fail_at): t), quiet=True)
    assert 0 < len(metrics(part)) < len(metrics(full))
    summary = train(toy_spec, part, (lambda s, n, t=PointReachTask(64): t), resume=True, quiet=True)
    assert summary["finished"]
    assert without_time(metrics(part)) == without_time(metrics(full))


@pytest.mark.slow
def test_resume_under_a_changed_spec_is_refused(tmp_path, toy_spec):
    run = tmp_path / "run"
    short = toy_spec.algorithm.model_copy(update={"iterations": 3})
    train(toy_spec.model_copy(update={"algorithm": short}), run, (lambda s, n, t=PointReachTask(64): t), quiet=True)
    with pytest.raises(RunFolderError, match="differs"):
        train(toy_spec, run, (lambda s, n, t=PointReachTask(64): t), resume=True, quiet=True)


@pytest.mark.slow
def test_existing_run_is_not_overwritten(tmp_path, toy_spec):
    train(toy_spec, tmp_path / "run", (lambda s, n, t=PointReachTask(64): t), quiet=True)
    with pytest.raises(RunFolderError, match="--resume"):
        train(toy_spec, tmp_path / "run", (lambda s, n, t=PointReachTask(64): t), quiet=True)


@pytest.mark.slow
def test_corrupted_checkpoint_gives_a_clear_error(tmp_path, toy_spec):
    run = tmp_path / "run"
    train(toy_spec, run, (lambda s, n, t=PointReachTask(64): t), quiet=True)
    (run / "checkpoints" / "latest.pt").write_bytes(b"\x00garbage" * 10)
    with pytest.raises(RunFolderError, match="corrupted"):
        train(toy_spec, run, (lambda s, n, t=PointReachTask(64): t), resume=True, quiet=True)
