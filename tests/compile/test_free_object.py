"""A free MJCF object (specs/cube_reorient_npg.yaml): its pose reaches the terms, and the refusals are one line."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SPECS


@pytest.fixture
def cube_dir(tmp_path: Path) -> Path:
    shutil.copy(SPECS / "cube_reorient_npg.yaml", tmp_path / "s.yaml")
    shutil.copytree(SPECS / "action", tmp_path / "action")
    shutil.copytree(SPECS / "assets", tmp_path / "assets")
    return tmp_path


def _errors(path: Path, *overrides: str) -> list[str]:
    from dexspec.cli.spec_cmds import model_check
    from dexspec.schema.loader import check_spec

    result = check_spec(path, list(overrides), model_check=model_check)
    return [str(p) for p in result.problems if p.severity == "error"]


def test_the_shipped_cube_validates(cube_dir: Path) -> None:
    assert _errors(cube_dir / "s.yaml") == []


def test_the_pose_reaches_the_observation_and_the_terms() -> None:
    from dexspec.compile.sim_task import SimVectorTask
    from tests.conftest import load

    spec = load("cube_reorient_npg.yaml")
    task = SimVectorTask(spec, 2, num_threads=1)
    obs = task.reset(0, init_angle=np.array([0.0, np.pi / 2]))
    names = list(task.observation_names)
    at = names.index("obj_x")
    assert names[at : at + 8] == [*(f"obj_{k}" for k in ("x", "y", "z", "qw", "qx", "qy", "qz")), "orientation_error"]
    assert np.allclose(obs[:, at : at + 3], [[0, 0, 0.025]] * 2)  # the cube's centre, resting on the floor
    assert np.allclose(obs[0, at + 3 : at + 7], [1, 0, 0, 0])
    assert np.allclose(obs[:, at + 7], [np.pi / 2, 0.0], atol=1e-9)  # goal: 90 deg about z (goal.euler)
    result = task.step(np.zeros((2, task.action_size)))
    terms = dict(zip(task.reward_term_names, result.reward_terms.T, strict=True))
    assert np.allclose(terms["error"], -5.0 * np.array([np.pi / 2, 0.0]), atol=0.05)
    assert np.allclose(result.success_signal, [np.pi / 2, 0.0], atol=0.05)


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (
            ["observation.terms=[joint_angles,object_pose,object_angle]"],
            "observation.terms: object_angle reads the angle of a hinge or slide; joint 'cube' in cube.xml "
            "is a free joint",
        ),
        (["~goal.euler", "+goal.angle=1.0"], "goal.angle: joint 'cube' in cube.xml is a free joint: its goal is"),
    ],
    ids=["angle_of_free", "angle_goal_on_free"],
)
def test_an_angle_of_a_free_joint_is_one_line(cube_dir: Path, overrides: list[str], expected: str) -> None:
    errors = _errors(cube_dir / "s.yaml", *overrides)
    assert len(errors) == 1 and expected in errors[0], errors
    assert "\n" not in errors[0]


def test_an_orientation_of_a_hinge_or_slide_is_one_line() -> None:
    terms = "observation.terms=[joint_angles,object_angle,object_pose]"
    turn = "+reward.turn={term:object_orientation_error,weight:-1.0}"
    errors = _errors(SPECS / "slider_npg.yaml", terms, turn)
    assert len(errors) == 2 and all("\n" not in e for e in errors), errors
    assert (
        "observation.terms: object_pose reads a free joint's orientation; joint 'slide' in slider.xml is a slide"
        in errors[0]
    )
    assert "reward.turn: object_orientation_error reads a free joint's orientation; joint 'slide'" in errors[1]
    errors = _errors(SPECS / "valve_npg.yaml", terms, turn)
    assert errors[1].endswith(
        "reward.turn: object_orientation_error reads a free joint's orientation; object 'valve' turns on a hinge"
    )


def test_a_free_body_beside_other_elements_is_refused(cube_dir: Path) -> None:
    xml = (cube_dir / "assets" / "cube.xml").read_text()
    (cube_dir / "assets" / "cube.xml").write_text(xml.replace("</worldbody>", '<geom size="0.01"/></worldbody>'))
    (err,) = _errors(cube_dir / "s.yaml")
    assert "free joint 'cube' in cube.xml: its body must be the worldbody's only element" in err
