"""Objects from MJCF files: validation's one-line errors, the state joint reaching the terms, and the slider task."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SPECS

HINGE_WITH_MESH = """<mujoco model="lever">
  <compiler angle="radian"/>
  <asset><mesh name="knob" file="knob.obj"/></asset>
  <worldbody>
    <body name="arm" pos="0 0 0.04">
      <joint name="pivot" type="hinge" axis="0 0 1" range="-1 1"/>
      <geom type="box" size="0.05 0.01 0.01"/>
      <site name="tip" pos="0.05 0 0"/>
    </body>
    <body name="puck" pos="0.1 0 0.02"><freejoint name="loose"/><geom type="sphere" size="0.01"/></body>
  </worldbody>
</mujoco>
"""


@pytest.fixture
def slider_dir(tmp_path: Path) -> Path:
    """A copy of the shipped slider spec and its asset, to break one thing at a time."""
    shutil.copy(SPECS / "slider_npg.yaml", tmp_path / "s.yaml")
    shutil.copytree(SPECS / "action", tmp_path / "action")
    shutil.copytree(SPECS / "assets", tmp_path / "assets")
    return tmp_path


def _errors(folder: Path, *overrides: str) -> list[str]:
    from dexspec.cli.spec_cmds import model_check
    from dexspec.schema.loader import check_spec

    result = check_spec(folder / "s.yaml", list(overrides), model_check=model_check)
    return [str(p) for p in result.problems if p.severity == "error"]


def test_the_shipped_slider_validates(slider_dir: Path) -> None:
    assert _errors(slider_dir) == []


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (["object.joint=slid"], "no joint 'slid' in slider.xml (hinge, slide and free joints there: slide (slide))"),
        (["object.file=assets/none.xml"], "assets/none.xml does not exist"),
        (["object.sites=[mark]"], "no site 'mark' in slider.xml (sites there: goal_mark, marker)"),
        (["object.file=../x.xml"], "../x.xml lies outside the spec's folder"),
        (["~goal.position", "+goal.angle=90deg"], "is a slide: its goal is a position in metres"),
        (["reward.error.params.joint=rail"], "'rail' in slider.xml is not a joint; joint_goal_error reads"),
    ],
    ids=["misspelled_joint", "missing_file", "missing_site", "path_escape", "angle_goal_on_slide", "term_joint"],
)
def test_each_mistake_is_one_line(slider_dir: Path, overrides: list[str], expected: str) -> None:
    errors = _errors(slider_dir, *overrides)
    assert len(errors) == 1 and expected in errors[0], errors
    assert "\n" not in errors[0]


def _lever(folder: Path, xml: str = HINGE_WITH_MESH, mesh: bool = False) -> None:
    (folder / "assets" / "lever.xml").write_text(xml)
    if mesh:  # a tetrahedron, as a Wavefront OBJ file
        (folder / "assets" / "knob.obj").write_text(
            "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
        )


LEVER = ["object.file=assets/lever.xml", "object.joint=pivot", "~object.initial_position", "~goal.position"]
LEVER += ["+goal.angle=0.5", "reward.error.params.joint=pivot", "object.sites=[tip]"]


def test_a_hinge_object_with_its_mesh_validates(slider_dir: Path) -> None:
    _lever(slider_dir, mesh=True)
    assert _errors(slider_dir, *LEVER) == []


def test_missing_mesh_and_wrong_joint_kind(slider_dir: Path) -> None:
    _lever(slider_dir)
    (missing,) = _errors(slider_dir, *LEVER)
    assert "lever.xml: mesh file knob.obj does not exist" in missing
    _lever(slider_dir, HINGE_WITH_MESH.replace('<freejoint name="loose"/>', '<joint name="loose" type="ball"/>'), True)
    ball = [o if o != "object.joint=pivot" else "object.joint=loose" for o in LEVER]
    (kind,) = _errors(slider_dir, *ball)  # one line: the term's joint is not reported against a bad state joint
    assert "joint 'loose' in lever.xml is a ball joint; the state joint must be a hinge, a slide or free" in kind
    assert "pivot (hinge)" in kind


@pytest.mark.parametrize(
    ("xml", "expected"),
    [
        ('<mujoco><include file="b.xml"/></mujoco>', "includes loop"),
        ('<mujoco><include file="../../x.xml"/></mujoco>', "lies outside the object's folder"),
        ("<mujoco><worldbody>" + '<geom size=".01"/>' * 10_001 + "</worldbody></mujoco>", "10001 geoms"),
        ("<mujoco><worldbody><body><joint name='j'/><geom size='.01'/></body></worldbody></mujoco>", "radians"),
        ("<mujoco><worldbody>", "not valid XML"),
    ],
    ids=["include_loop", "include_escape", "too_many_geoms", "degrees", "bad_xml"],
)
def test_hostile_files_are_refused_with_one_line(tmp_path: Path, xml: str, expected: str) -> None:
    from dexspec.compile.objects.mjcf_check import compile_file

    (tmp_path / "a.xml").write_text(xml)
    (tmp_path / "b.xml").write_text('<mujoco><include file="a.xml"/></mujoco>')
    model, problems = compile_file(tmp_path / "a.xml")
    assert model is None and len(problems) == 1 and expected in problems[0], problems


def test_validate_cli_prints_the_line_of_the_field(slider_dir: Path) -> None:
    text = (slider_dir / "s.yaml").read_text().replace("joint: slide   ", "joint: slyde   ")
    (slider_dir / "s.yaml").write_text(text)
    dexspec = str(Path(sys.executable).with_name("dexspec"))
    out = subprocess.run([dexspec, "validate", "s.yaml"], cwd=slider_dir, capture_output=True, text=True)
    assert out.returncode == 1
    line = next(n for n, t in enumerate(text.splitlines(), 1) if "slyde" in t)
    assert f"s.yaml:{line}:" in out.stderr and "object.joint: no joint 'slyde' in slider.xml" in out.stderr


def test_the_state_joint_and_a_body_reach_the_terms() -> None:
    from dexspec.compile.sim_task import SimVectorTask
    from tests.conftest import load

    spec = load(
        "slider_npg.yaml",
        "+reward.height={term:body_height,weight:1.0,params:{body:bar}}",
        "+reward.gap={term:site_distance,weight:1.0,params:{a:marker,b:goal_mark}}",
    )
    task = SimVectorTask(spec, 3, num_threads=1)
    task.reset(0, init_angle=np.array([-0.02, 0.0, 0.01]))
    result = task.step(np.zeros((3, 9)))
    x = result.info["object_angle"]
    assert np.allclose(x, [-0.02, 0.0, 0.01], atol=2e-3)  # the bar barely moves untouched
    terms = dict(zip(task.reward_term_names, result.reward_terms.T, strict=True))
    goal = spec.goal.position
    assert np.allclose(terms["error"], -50.0 * np.abs(x - goal))
    assert np.allclose(terms["height"], 0.04, atol=1e-3)  # the bar's origin, 4 cm up
    gap = np.hypot(0.03 - x, 0.07)  # goal_mark is at (0.03, 0.07, 0.001), the marker 6 cm up on the bar
    assert np.allclose(terms["gap"], np.sqrt(gap**2 + 0.059**2), atol=2e-3)


def test_the_resolved_spec_of_a_run_folder_builds_again(tmp_path: Path) -> None:
    """A run folder's spec.yaml writes every field (initial_angle [0, 0] too): evaluation must build from it."""
    import yaml

    from dexspec.compile.model import build
    from dexspec.schema.models import Spec
    from dexspec.schema.render import spec_yaml
    from tests.conftest import load

    again = Spec.model_validate(yaml.safe_load(spec_yaml(load("slider_npg.yaml"))))
    assert build(again).object_joint == "object/slide"


def test_a_slides_start_range_is_the_robustness_sweeps_jitter() -> None:
    """`dexspec eval --robustness` jitters a swept start by the spec's start range in the state joint's unit."""
    from dexspec.runtime.evaluate import start_jitter
    from tests.conftest import load

    assert np.allclose(start_jitter(load("slider_npg.yaml")), (-0.005, 0.005))  # initial_position, metres
