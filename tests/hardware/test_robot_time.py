"""Robot time is spent in the open: the chance level is opt-in on hardware, `validate --hardware` states the robot
minutes of a run before it starts, and every phase of episodes outside the training loop prints a line per episode
(the chance level, the random baseline, a confirmation), in simulation too, and nothing with quiet."""

from __future__ import annotations

import pytest
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.hardware.driver.preflight import robot_time_phases
from dexspec.launch.tasks import make_task
from dexspec.runtime.trainer import train
from dexspec.schema.loader import SpecError, load_spec
from hardware.hardware_helpers import LOCKSTEP, hw_spec

TINY = ["algorithm.iterations=1", "algorithm.trajectories_per_iter=2", "algorithm.horizon=2", "evaluation.rollouts=1"]
FEW = ["++evaluation.confirm=0.5", "++evaluation.confirm_rollouts=4", "++logging.mcap=false"]  # 4 confirm 0.5


def test_the_chance_level_is_opt_in_on_hardware():
    assert not hw_spec().chance_level  # evaluation.chance: auto = off on hardware
    assert hw_spec("++evaluation.chance=on").chance_level
    sim = load_spec(SPECS / "valve_npg.yaml")
    assert sim.evaluation.chance == "auto" and sim.chance_level  # auto = on in simulation
    assert not load_spec(SPECS / "valve_npg.yaml", ["++evaluation.chance=off"]).chance_level
    with pytest.raises(SpecError, match="evaluation.chance: expected auto, on \\(true\\) or off \\(false\\)"):
        load_spec(SPECS / "valve_npg.yaml", ["++evaluation.chance=maybe"])


def test_validate_hardware_states_the_robot_minutes_of_every_phase():
    overrides = [f"hardware.port='{LOCKSTEP}'", *TINY[:2], "evaluation.rollouts=1"]
    result = CliRunner().invoke(app, ["validate", "--hardware", str(SPECS / "valve_hw.yaml"), *overrides])
    assert result.exit_code == 0, result.output
    phases = robot_time_phases(load_spec(SPECS / "valve_hw.yaml", overrides))
    assert [(name, n) for name, (n, _) in phases.items()] == [
        ("random baseline", 2),
        ("training", 2),
        ("evaluation", 1),
        ("confirmation", 40),
    ]
    total = sum(s for _, s in phases.values()) / 60
    assert f"robot time for the whole run: {total:.1f} min (random baseline 2 episodes" in result.output
    assert "confirmation 40 episodes" in result.output and "chance level off (evaluation.chance: auto)" in result.output


def test_a_hardware_run_prints_a_line_per_episode_of_the_chance_level(tmp_path, capsys):
    spec = hw_spec(*TINY, *FEW, "++evaluation.chance=on")
    train(spec, tmp_path / "loud", make_task, quiet=False)
    err = capsys.readouterr().err
    for k in range(1, 9):  # random then initial policy, 4 each
        assert f"chance level: episode {k}/8, robot time so far " in err
    train(spec, tmp_path / "quiet", make_task, quiet=True)
    assert "chance level:" not in capsys.readouterr().err


def test_the_random_baseline_on_hardware_prints_its_episodes(tmp_path, capsys):
    train(hw_spec(*TINY, *FEW), tmp_path / "run", make_task, quiet=False)
    err = capsys.readouterr().err
    assert "random baseline: episode 1/2, robot time so far" in err and "random baseline: episode 2/2" in err
    assert "chance level:" not in err


def test_a_confirmation_prints_a_line_per_episode_unless_quiet(tmp_path, capsys):
    spec = hw_spec(*TINY, *FEW, "goal.angle=0deg")  # the valve starts at the goal: the evaluation passes at once
    train(spec, tmp_path / "loud", make_task, quiet=False)
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("confirmation: episode")]
    assert [line.split(",")[0] for line in lines] == [f"confirmation: episode {k}/4" for k in range(1, 5)]
    assert lines[-1].startswith("confirmation: episode 4/4, robot time so far ")
    train(spec, tmp_path / "quiet", make_task, quiet=True)
    assert "confirmation:" not in capsys.readouterr().err


def test_the_same_lines_in_simulation(tmp_path, capsys):
    spec = load_spec(SPECS / "valve_npg.yaml", [*TINY, *FEW])
    train(spec, tmp_path / "loud", make_task, quiet=False)
    err = capsys.readouterr().err
    assert "chance level: episode 8/8, " in err and " elapsed" in err  # simulated: elapsed time, not robot time
    train(spec, tmp_path / "quiet", make_task, quiet=True)
    assert "chance level:" not in capsys.readouterr().err
