"""`dexspec eval` and `dexspec render --policy` on a run folder someone else may have edited: the spec must be the
one the checkpoint was trained with, and everything wrong with the folder is one line, never a traceback."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest
import torch
import yaml
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app

TINY = ["algorithm.iterations=1", "algorithm.trajectories_per_iter=4", "algorithm.horizon=6", "evaluation.rollouts=2"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train
    from dexspec.schema.loader import load_spec

    run = tmp_path_factory.mktemp("trained") / "run"
    train(load_spec(SPECS / "valve_npg.yaml", TINY), run, make_task, quiet=True)
    return run


@pytest.fixture
def run(trained: Path, tmp_path: Path) -> Path:
    """A private copy of the trained run folder that the test may edit."""
    return Path(shutil.copytree(trained, tmp_path / "run"))


def edit_spec(run: Path, change) -> None:
    data = yaml.safe_load((run / "spec.yaml").read_text())
    change(data)
    (run / "spec.yaml").write_text(yaml.safe_dump(data, sort_keys=False))


def one_line_error(result) -> str:
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    lines = [line for line in result.stderr.strip().splitlines() if not line.startswith("note:")]
    assert len(lines) == 1, result.stderr
    return lines[0]


def loosen_success(data: dict) -> None:
    data["success"]["threshold"] = 3.14


@pytest.mark.slow
def test_eval_of_the_untouched_run_works(run: Path) -> None:
    result = CliRunner().invoke(app, ["eval", str(run)])
    assert result.exit_code == 0, result.output
    assert "note:" not in result.output
    assert json.loads((run / "eval" / "robustness.json").read_text())["evaluated_under"]["same_spec"] is True


def test_eval_refuses_an_edited_spec_unless_asked_explicitly(run: Path) -> None:
    edit_spec(run, loosen_success)
    line = one_line_error(CliRunner().invoke(app, ["eval", str(run)]))
    assert "spec.yaml: not the spec" in line and f"--spec {run / 'spec.yaml'}" in line
    assert not (run / "eval").exists()

    asked = CliRunner().invoke(app, ["eval", str(run), "--spec", str(run / "spec.yaml")])
    assert asked.exit_code == 0, asked.output
    assert "note: evaluating under" in asked.stdout and "not the spec the policy was trained with" in asked.stdout
    under = json.loads((run / "eval" / "robustness.json").read_text())["evaluated_under"]
    assert under["same_spec"] is False and under["spec"] == str(run / "spec.yaml")
    assert yaml.safe_load((run / "eval" / "spec.yaml").read_text())["success"]["threshold"] == 3.14


def test_eval_on_invalid_yaml_is_one_line(run: Path) -> None:
    (run / "spec.yaml").write_text("name: [unclosed\nseed: 0\n")
    line = one_line_error(CliRunner().invoke(app, ["eval", str(run)]))
    assert line.startswith(f"{run / 'spec.yaml'}:") and "not valid YAML" in line


def test_eval_under_a_spec_whose_sizes_do_not_fit_the_policy_is_one_line(run: Path, tmp_path: Path) -> None:
    edit_spec(run, lambda d: d["algorithm"]["policy"].update(hidden_sizes=[8]))  # the checkpoint's shapes win
    assert CliRunner().invoke(app, ["eval", str(run), "--spec", str(run / "spec.yaml")]).exit_code == 0
    edit_spec(run, lambda d: d["observation"].update(terms=["joint_angles", "object_angle"]))
    line = one_line_error(CliRunner().invoke(app, ["eval", str(run), "--spec", str(run / "spec.yaml")]))
    assert "observation/action sizes 10/9, the policy expects 20/9" in line


def test_eval_of_a_crafted_checkpoint_runs_no_code(run: Path, tmp_path: Path) -> None:
    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))

    state = torch.load(run / "checkpoints" / "latest.pt", weights_only=True)
    state["policy"] = Payload()
    torch.save(state, run / "checkpoints" / "latest.pt")
    line = one_line_error(CliRunner().invoke(app, ["eval", str(run)]))
    assert "latest.pt: checkpoint is corrupted or not a dexspec checkpoint" in line
    assert not marker.exists()


def test_render_refuses_a_spec_the_policy_was_not_trained_with(run: Path, tmp_path: Path) -> None:
    edit_spec(run, loosen_success)
    args = ["render", str(run / "spec.yaml"), "--policy", str(run), "--out", str(tmp_path / "x.mp4"), "--steps", "2"]
    line = one_line_error(CliRunner().invoke(app, args))
    assert f"{run / 'spec.yaml'}: not the spec" in line and "--other-spec" in line
    edit_spec(run, lambda d: d["observation"].update(terms=["joint_angles", "object_angle"]))
    line = one_line_error(CliRunner().invoke(app, [*args, "--other-spec"]))
    assert "observation/action sizes 10/9, the policy expects 20/9" in line
    assert not (tmp_path / "x.mp4").exists()


def test_eval_says_in_one_line_when_other_code_trained_the_run(run: Path) -> None:
    summary = json.loads((run / "summary.json").read_text())
    summary["code_version"] = {"version": "0.0.9", "git_commit": "0" * 40, "git_dirty": False}
    (run / "summary.json").write_text(json.dumps(summary))
    result = CliRunner().invoke(app, ["eval", str(run), "--rollouts", "2", "--mode", "deterministic"])
    assert result.exit_code == 0, result.output
    notes = [line for line in result.output.splitlines() if line.startswith("note: trained by dexspec 0.0.9")]
    assert notes and "commit 000000000000" in notes[0]
