"""`dexspec demos generate --policy RUN` and `--controller NAME`: demonstrators other than the object type's scripted
controller. A run's deterministic policy is the demonstrator (labels: its mean action on the recorded observation;
executed: that plus the execution noise), loaded by the run folder's validated loader and refused in one line when
the demo spec's observation/action layout is not the one it was trained on; a scripted controller can be picked by
name (an MJCF valve can use the valve gait)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app

NPG = str(SPECS / "valve_npg.yaml")
TINY = ["algorithm.iterations=1", "algorithm.trajectories_per_iter=4", "algorithm.horizon=6", "evaluation.rollouts=2"]
EASY = "goal.angle=0deg"  # the valve starts near 0deg: within 20deg of the goal without a trained policy


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    """One NPG iteration on the valve: an untrained-looking policy, but a real run folder and checkpoint."""
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train
    from dexspec.schema.loader import load_spec

    folder = tmp_path_factory.mktemp("demo_policy") / "run"
    train(load_spec(SPECS / "valve_npg.yaml", TINY), folder, make_task, quiet=True)
    return folder


def _generate(*args: str):
    return CliRunner().invoke(app, ["demos", "generate", *args])


def _one_line(result, code: int) -> str:
    assert result.exit_code == code, result.output
    assert "Traceback" not in result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.slow
def test_policy_demos_are_labelled_with_the_policys_mean_action(run: Path, tmp_path: Path) -> None:
    import torch

    from dexspec.demos.format import read_demos
    from dexspec.runtime.evaluate import open_run

    out = tmp_path / "d.mcap"
    result = _generate(NPG, EASY, "--policy", str(run), "--n", "2", "--horizon", "6", "--out", str(out))
    assert result.exit_code == 0, result.output
    meta, episodes = read_demos(out)
    assert len(episodes) == 2 and all(e.success for e in episodes)
    assert f"policy {run} (checkpoint latest, trained at commit" in meta["source"]  # no trained.pt: the latest
    policy = open_run(run).policy
    for episode in episodes:
        mean = policy.act(torch.from_numpy(episode.observations), None, True).double().numpy()
        np.testing.assert_allclose(episode.actions, np.clip(mean, -1.0, 1.0), atol=1e-6)
    # the executed actions carried noise: the two episodes from different starts are different trajectories
    assert not np.allclose(episodes[0].observations, episodes[1].observations)


@pytest.mark.slow
def test_policy_that_rarely_succeeds_is_refused_in_one_line(run: Path, tmp_path: Path) -> None:
    out = tmp_path / "d.mcap"
    result = _generate(
        NPG, "success.threshold=0.01deg", "--policy", str(run), "--n", "2", "--horizon", "6", "--out", str(out)
    )
    line = _one_line(result, 1)
    assert line.startswith(f"policy {run} (checkpoint latest") and "succeeded in only 0 of 8 episodes; need 2" in line
    assert not out.exists()


@pytest.mark.slow
def test_policy_under_a_spec_of_another_observation_layout_is_refused(run: Path, tmp_path: Path) -> None:
    out = tmp_path / "d.mcap"
    result = _generate(NPG, "observation.terms=[joint_angles,object_angle]", "--policy", str(run), "--out", str(out))
    line = _one_line(result, 1)
    assert line.startswith(f"{NPG}: not the observation/action layout {run} was trained on (observation size")
    assert not out.exists()


@pytest.mark.slow
def test_policy_checkpoint_the_run_never_reached_is_one_line(run: Path, tmp_path: Path) -> None:
    result = _generate(NPG, "--policy", str(run), "--checkpoint", "hold", "--out", str(tmp_path / "d.mcap"))
    assert "no such checkpoint (the run never reached 'hold'?)" in _one_line(result, 1)


def test_controller_by_name_drives_the_valve_gait(tmp_path: Path) -> None:
    out = tmp_path / "d.mcap"
    result = _generate(NPG, EASY, "--controller", "valve", "--n", "1", "--horizon", "4", "--out", str(out))
    assert result.exit_code == 0, result.output
    from dexspec.demos.format import read_demos

    meta, episodes = read_demos(out)
    assert meta["source"].startswith("scripted controller valve, seed 0, 4 steps") and len(episodes) == 1


def test_unknown_controller_lists_the_known_ones(tmp_path: Path) -> None:
    result = _generate(NPG, "--controller", "crank", "--out", str(tmp_path / "d.mcap"))
    assert _one_line(result, 2) == "error: --controller crank: expected one of valve, box, door"


def test_controller_and_policy_together_is_a_usage_error(tmp_path: Path) -> None:
    result = _generate(NPG, "--controller", "valve", "--policy", str(tmp_path), "--out", str(tmp_path / "d.mcap"))
    assert "pick one demonstrator" in _one_line(result, 2)
