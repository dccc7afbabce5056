"""After a robot stop, `dexspec run` says where the run is and how to go on: `--resume` of that folder, which resumes
from its checkpoint or, before the first one, starts the run over."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import REPO
from typer.testing import CliRunner

from dexspec.cli import app

VALVE = str(REPO / "specs" / "valve_npg.yaml")


def _stopping_train(write_checkpoint: bool):
    def train(spec, run_dir, make_task, resume=False, quiet=False):
        from dexspec.hardware.driver.safety import SafetyStop

        run_dir = Path(run_dir)
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "spec.yaml").write_text("name: stand-in\n")
        if write_checkpoint:
            (run_dir / "checkpoints").mkdir(exist_ok=True)
            (run_dir / "checkpoints" / "latest.pt").write_bytes(b"stand-in")
        raise SafetyStop("watchdog: the bus stopped answering for more than 0.100 s; torque is off")

    return train


@pytest.fixture
def in_tmp(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _the_run_folder(tmp_path: Path) -> Path:
    (folder,) = [p.parent for p in (tmp_path / "outputs").rglob("spec.yaml")]
    return folder  # absolute, as Hydra reports it


def test_a_stop_before_any_checkpoint_advises_starting_that_folder_over(in_tmp, monkeypatch):
    """Not a new run's command: with a named hydra.run.dir it would be refused ("already holds a run"); resuming a
    folder without a checkpoint starts it over from its spec.yaml (tests/cli/test_dead_end.py runs it)."""
    from dexspec.runtime import trainer

    monkeypatch.setattr(trainer, "train", _stopping_train(write_checkpoint=False))
    result = CliRunner().invoke(app, ["run", VALVE, "algorithm.iterations=2", "--quiet"])
    assert result.exit_code == 1, result.output
    assert "stopped: watchdog" in result.output and "Traceback" not in result.output
    assert f"start the run over with: dexspec run --resume {_the_run_folder(in_tmp)}" in result.output


def test_a_stop_after_a_checkpoint_advises_resuming_that_very_folder(in_tmp, monkeypatch):
    from dexspec.runtime import trainer

    monkeypatch.setattr(trainer, "train", _stopping_train(write_checkpoint=True))
    result = CliRunner().invoke(app, ["run", VALVE, "--quiet"])
    assert result.exit_code == 1, result.output
    assert f"resume with: dexspec run --resume {_the_run_folder(in_tmp)}" in result.output
    assert "RUN_DIR" not in result.output


def test_a_stop_during_resume_names_the_resumed_folder(in_tmp, monkeypatch):
    from conftest import load

    from dexspec.runtime import trainer
    from dexspec.runtime.run_folder import spec_to_yaml

    run = in_tmp / "my run"
    run.mkdir()
    (run / "spec.yaml").write_text(spec_to_yaml(load("valve_npg.yaml")))
    monkeypatch.setattr(trainer, "train", _stopping_train(write_checkpoint=True))
    result = CliRunner().invoke(app, ["run", "--resume", str(run), "--quiet"])
    assert result.exit_code == 1, result.output
    assert f"resume with: dexspec run --resume '{run}'" in result.output
