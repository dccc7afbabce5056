"""`dexspec run` and run folders: a new run never shares a folder, one writer per folder, Ctrl-C and write errors end
with one line and a non-zero exit code, the folder stays resumable."""

from __future__ import annotations

import errno
import importlib.util
import os
from datetime import datetime
from pathlib import Path

import pytest
import yaml
from conftest import REPO
from typer.testing import CliRunner

from dexspec.cli import app

VALVE = str(REPO / "specs" / "valve_npg.yaml")
_spec = importlib.util.spec_from_file_location("fakerun_cli2", REPO / "tests" / "analysis" / "fakerun.py")
fakerun = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fakerun)


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> list[dict]:
    from dexspec.runtime import trainer

    monkeypatch.setattr(trainer, "train", fakerun.fake_train)
    monkeypatch.chdir(tmp_path)
    fakerun.CALLS.clear()
    return fakerun.CALLS


class FrozenClock(datetime):
    """Every run starts in the same second."""

    @classmethod
    def now(cls, tz=None):
        return cls(2026, 12, 16, 12, 0, 0)


@pytest.mark.slow
def test_two_runs_started_in_the_same_second_get_their_own_folders(fake, monkeypatch) -> None:
    from dexspec.launch import hydra_app

    monkeypatch.setattr(hydra_app, "datetime", FrozenClock, raising=False)
    first = CliRunner().invoke(app, ["run", VALVE, "seed=1", "algorithm.iterations=2"])
    second = CliRunner().invoke(app, ["run", VALVE, "seed=2", "algorithm.iterations=2"])
    assert first.exit_code == 0 and second.exit_code == 0, first.output + second.output
    a, b = (call["run_dir"] for call in fake)
    assert a != b and a.name == "12-00-00" and b.name == "12-00-00-1"
    for folder, seed in ((a, 1), (b, 2)):  # each folder's files describe its own run
        assert yaml.safe_load((folder / "spec.yaml").read_text())["seed"] == seed
        assert f"seed={seed}" in yaml.safe_load((folder / ".hydra" / "overrides.yaml").read_text())
    sweeps = [CliRunner().invoke(app, ["run", VALVE, "-m", "seed=3,4", "algorithm.iterations=2"]) for _ in range(2)]
    assert all(s.exit_code == 0 for s in sweeps), [s.output for s in sweeps]
    roots = {call["run_dir"].parent for call in fake[2:]}
    assert {r.name for r in roots} == {"12-00-00", "12-00-00-1"}


def test_a_named_run_folder_that_holds_a_run_is_refused_before_anything_is_written(fake) -> None:
    assert (
        CliRunner().invoke(app, ["run", VALVE, "seed=1", "algorithm.iterations=2", "hydra.run.dir=mine"]).exit_code == 0
    )
    overrides = (Path("mine") / ".hydra" / "overrides.yaml").read_text()
    again = CliRunner().invoke(app, ["run", VALVE, "seed=2", "algorithm.iterations=2", "hydra.run.dir=mine"])
    assert again.exit_code == 1 and "mine already holds a run" in again.stderr and len(fake) == 1
    assert (Path("mine") / ".hydra" / "overrides.yaml").read_text() == overrides


@pytest.mark.slow
def test_ctrl_c_in_a_sweep_exits_130_and_starts_no_further_job(fake, monkeypatch) -> None:
    from dexspec.runtime import trainer
    from dexspec.runtime.run_folder import RunInterrupted

    def interrupted(spec, run_dir, make_task=None, resume=False, quiet=False):
        fake.append({"run_dir": run_dir})
        raise RunInterrupted(f"interrupted after iteration 1; resume with: dexspec run --resume {run_dir}")

    monkeypatch.setattr(trainer, "train", interrupted)
    result = CliRunner().invoke(app, ["run", VALVE, "-m", "seed=0,1,2", "algorithm.iterations=2"])
    assert result.exit_code == 130, result.output
    assert len(fake) == 1  # jobs 1 and 2 never started
    assert result.stderr.strip().splitlines() == [
        f"interrupted after iteration 1; resume with: dexspec run --resume {fake[0]['run_dir']}"
    ]


@pytest.fixture
def toy_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A finished 2-iteration run of the numpy toy task; `dexspec run --resume` trains it on the toy task too."""
    from runtime.toy_task import PointReachTask

    from dexspec.launch import tasks
    from dexspec.runtime.trainer import train
    from dexspec.schema import Spec

    spec = Spec.model_validate(
        {
            "name": "toy",
            "observation": {"terms": ["joint_angles", "object_angle"]},
            "reward": {"distance": {"term": "object_angle_error", "weight": -1.0}},
            "algorithm": {"trajectories_per_iter": 16, "horizon": 5, "iterations": 2, "policy": {"hidden_sizes": [8]}},
            "evaluation": {"rollouts": 2, "every": 1, "stop_when_trained": False},
        }
    )
    monkeypatch.setattr(tasks, "make_task", lambda s, n: PointReachTask(16))
    train(spec, tmp_path / "toy", tasks.make_task, quiet=True)
    return tmp_path / "toy"


@pytest.mark.slow
def test_resume_of_a_folder_another_process_writes_is_one_line(toy_run: Path) -> None:
    from dexspec.runtime.run_folder import RunFolder

    holder = RunFolder(toy_run, ["distance"])
    holder.lock()
    try:
        result = CliRunner().invoke(app, ["run", "--resume", str(toy_run), "--quiet"])
    finally:
        holder.unlock()
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert result.stderr.strip().splitlines() == [
        f"{toy_run}: another dexspec process (pid {os.getpid()}) is writing this run folder; "
        "wait for it to finish or stop it (one writer per run folder)"
    ]
    assert CliRunner().invoke(app, ["run", "--resume", str(toy_run), "--quiet"]).exit_code == 0


def test_read_only_run_folder_is_one_line_and_stays_resumable(toy_run: Path, monkeypatch) -> None:
    real_fsync = os.fsync

    def read_only(fd: int) -> None:
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(os, "fsync", read_only)
    result = CliRunner().invoke(app, ["run", "--resume", str(toy_run), "--quiet"])
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert result.stderr.strip().splitlines() == [
        f"{toy_run / 'spec.yaml'}: cannot write (Read-only file system); fix it, then resume with: "
        f"dexspec run --resume {toy_run.resolve()}"
    ]
    assert not [p.name for p in toy_run.iterdir() if p.name.endswith(".tmp")]
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert CliRunner().invoke(app, ["run", "--resume", str(toy_run), "--quiet"]).exit_code == 0
