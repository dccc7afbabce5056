"""Robots from MJCF files: validation's one-line errors, the shipped 4-finger claw, and one joint-limit merge rule
that the simulation, the hardware's safety layer and validation all apply."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SPECS

CLAW4 = "claw4_valve_npg.yaml"


@pytest.fixture
def claw_dir(tmp_path: Path) -> Path:
    """A copy of the shipped claw spec, the spec it extends and its assets, to break one thing at a time."""
    for name in (CLAW4, "valve_npg.yaml"):
        shutil.copy(SPECS / name, tmp_path / name)
    for group in ("action", "reward", "sim2real", "assets"):
        shutil.copytree(SPECS / group, tmp_path / group)
    return tmp_path


def _errors(folder: Path, *overrides: str) -> list[str]:
    from dexspec.cli.spec_cmds import model_check
    from dexspec.schema.loader import check_spec

    result = check_spec(folder / CLAW4, list(overrides), model_check=model_check)
    return [str(p) for p in result.problems if p.severity == "error"]


def test_the_shipped_claw_validates(claw_dir: Path) -> None:
    assert _errors(claw_dir) == []
    assert _errors(claw_dir, "backend=hardware") == []


PUCK = '<body name="puck" pos="0.2 0 0.05"><freejoint name="loose"/><geom type="sphere" size="0.01"/></body>'


@pytest.mark.parametrize(
    ("overrides", "expected"),
    [
        (
            ["robot.joints.0=f0_bse"],
            "robot.joints[0]: no joint 'f0_bse' in claw4.xml (hinge and slide joints there: f0_base (hinge)",
        ),
        (
            ["robot.joints.0=loose"],
            "joint 'loose' in claw4.xml is a free joint; a commanded joint must be a hinge or a slide",
        ),
        (["robot.file=assets/none.xml"], "assets/none.xml does not exist"),
        (["robot.file=../claw4.xml"], "../claw4.xml lies outside the spec's folder"),
        (["robot.servo=xm430"], "unknown servo profile 'xm430'; did you mean 'xm430_w210'?"),
        (["robot.fingertip_sites.3=f3_tipsite"], "no site 'f3_tipsite' in claw4.xml (sites there: f0_tip_site"),
        (["+robot.joint_limits.f0_base=[-1,1]"], "is outside the physical range of claw4.xml joint f0_base"),
        (["+robot.joint_limits.f9_base=[-1,1]"], "unknown joint 'f9_base' of robot claw4.xml; did you mean"),
        (["robot.default_pose=[0,0]"], "2 angles for the 12 joints of robot.joints"),
        (["backend=hardware", "hardware.motor_ids=[1,2,3]"], "3 motor ids for the 12 joints of claw4.xml"),
        (
            ["backend=hardware", "+robot.servo_overrides.max_velocity=1.0"],
            "2.094 rad/s is looser than the claw4.xml profile's joint speed limit 1 rad/s",
        ),
    ],
    ids=[
        "misspelled_joint",
        "wrong_kind",
        "missing_file",
        "path_escape",
        "unknown_servo",
        "missing_site",
        "limit_outside",
        "limit_unknown_joint",
        "pose_length",
        "motor_ids",
        "speed_looser_than_profile",
    ],
)
def test_each_mistake_is_one_line(claw_dir: Path, overrides: list[str], expected: str) -> None:
    xml = claw_dir / "assets" / "claw4.xml"
    xml.write_text(xml.read_text().replace("  </worldbody>", f"    {PUCK}\n  </worldbody>"))
    (claw_dir.parent / "claw4.xml").write_text(xml.read_text())  # exists, but outside the spec's folder
    errors = _errors(claw_dir, *overrides)
    assert len(errors) == 1 and expected in errors[0], errors
    assert "\n" not in errors[0]


def test_a_file_with_its_own_actuators_is_refused(claw_dir: Path) -> None:
    xml = claw_dir / "assets" / "claw4.xml"
    act = '<actuator><position joint="f0_base" kp="4"/></actuator>\n</mujoco>'
    xml.write_text(xml.read_text().replace("</mujoco>", act))
    (error,) = _errors(claw_dir)
    assert "claw4.xml has 1 actuators; the servo profile 'xm430_w210' adds one position servo per joint" in error


def test_the_description_reads_ranges_as_mujoco_does(tmp_path: Path) -> None:
    """Default classes, childclass and an include: the standard-library reader agrees with MuJoCo's compiler."""
    import mujoco

    from dexspec.schema.robot_description import read_joints

    (tmp_path / "arm.xml").write_text(
        '<mujoco><body name="b2" childclass="wide"><joint name="c"/><joint name="d" class="narrow"/>'
        '<geom size=".01"/></body></mujoco>'
    )
    (tmp_path / "r.xml").write_text(
        '<mujoco><compiler angle="radian"/><default><joint range="-1 1"/><default class="wide">'
        '<joint range="-2 2"/><default class="narrow"><joint range="-0.5 0.25" type="slide"/></default></default>'
        '</default><worldbody><body name="b1"><joint name="a"/><joint name="b" range="-3 0.5"/>'
        '<joint name="u" limited="false"/><geom size=".01"/></body><include file="arm.xml"/></worldbody></mujoco>'
    )
    file = tmp_path / "r.xml"
    stat = file.stat()
    found = read_joints(str(file), stat.st_mtime_ns, stat.st_size)
    model = mujoco.MjModel.from_xml_path(str(file))
    kinds = {2: "slide", 3: "hinge"}
    for name, (kind, rng) in found.items():
        jid = model.joint(name).id
        assert kind == kinds[int(model.jnt_type[jid])], name
        if model.jnt_limited[jid]:
            assert rng == tuple(model.jnt_range[jid]), name
        else:
            assert rng is None, name
    assert set(found) == {"a", "b", "u", "c", "d"}


def test_the_claw_compiles_and_takes_1000_random_steps() -> None:
    from dexspec.compile.model import build
    from dexspec.compile.sim_task import SimVectorTask
    from tests.conftest import load

    spec = load(CLAW4)
    info = build(spec)
    assert len(info.joint_names) == 12 and len(info.fingertip_sites) == 4
    assert np.allclose(info.robot.default_qpos, [0, -0.9, 1.5] * 4)
    task = SimVectorTask(spec, 2, num_threads=1)
    obs = task.reset(0)
    assert obs.shape == (2, task.observation_size)
    rng = np.random.default_rng(0)
    for _ in range(1000):
        result = task.step(rng.uniform(-1, 1, (2, 12)))
        assert np.all(np.isfinite(result.observation)) and np.all(np.isfinite(result.reward))


LIMITS = ["+robot.joint_limits.f0_base=[-20deg,10deg]", "+robot.joint_limits.f3_tip=[0,1]"]


@pytest.mark.parametrize(("name", "limits"), [(CLAW4, LIMITS), ("valve_npg.yaml", LIMITS[:1])])
def test_sim_hardware_and_validation_agree_on_joint_limits(name: str, limits: list[str]) -> None:
    """One merge rule: the simulated actuators' command range, the hardware safety layer's clamp and the range
    validation accepts are the same narrowed range; a limit past the physical range is refused by all three."""
    from dexspec.compile.model import build
    from dexspec.hardware.driver.safety import limits_of
    from dexspec.schema.loader import check_spec, load_spec
    from dexspec.schema.robot_description import describe

    over = ["backend=hardware", "++hardware.port=emulator", *limits]
    spec = load_spec(SPECS / name, over, require_demos=False)  # validation accepts it
    sim = build(spec).robot.ctrl_range
    hw = limits_of(spec)
    assert np.array_equal(sim[:, 0], hw.low) and np.array_equal(sim[:, 1], hw.high)
    joints = describe(spec).joint_names
    i = joints.index("f0_base")
    assert sim[i].tolist() == [math.radians(-20), math.radians(10)]
    untouched = joints.index("f1_mid")
    assert sim[untouched].tolist() == [-math.pi / 3, math.pi / 3]

    wide = [*over[:2], "+robot.joint_limits.f0_base=[-40deg,10deg]"]
    (problem,) = [p for p in check_spec(SPECS / name, wide, require_demos=False).problems if p.severity == "error"]
    assert "is outside the physical range" in problem.message
    bad = spec.model_copy(deep=True)
    bad.robot.joint_limits["f0_base"].low = math.radians(-40)
    for consumer in (lambda: build(bad), lambda: limits_of(bad)):
        with pytest.raises(ValueError, match="robot.joint_limits.f0_base: .* is outside the physical range"):
            consumer()


@pytest.mark.slow
def test_the_claw_runs_through_the_cli_over_the_bus_emulator(tmp_path: Path, monkeypatch) -> None:
    """`dexspec run` on the hardware backend: 12 finger servos and the valve's, the emulator's MuJoCo plant built
    from the same spec (the claw's file), one training iteration and an evaluation."""
    import json

    from typer.testing import CliRunner

    from dexspec.cli import app

    monkeypatch.chdir(tmp_path)
    args = ["backend=hardware", "hardware.port='emulator://mujoco?lockstep=1'", "algorithm.iterations=1"]
    args += ["algorithm.trajectories_per_iter=2", "algorithm.horizon=5", "evaluation.rollouts=1"]
    args += ["++evaluation.chance=false", "hardware.motor_ids=[1,2,3,4,5,6,7,8,9,10,11,12]", "--quiet"]
    result = CliRunner().invoke(app, ["run", str(SPECS / CLAW4), *args])
    assert result.exit_code == 0, result.output
    (summary,) = list(tmp_path.rglob("summary.json"))
    data = json.loads(summary.read_text())
    assert data["finished"] and data["iterations"] == 1 and data["spec_name"] == "claw4_valve_npg"


def _with_actuators(claw_dir: Path, line: str) -> None:
    joints = [f"f{i}_{j}" for i in range(4) for j in ("base", "mid", "tip")]
    xml = claw_dir / "assets" / "claw4.xml"
    body = "".join(line.format(joint=j) for j in joints)
    xml.write_text(xml.read_text().replace("</mujoco>", f"<actuator>{body}</actuator>\n</mujoco>"))


FILE_SERVO = ["robot.servo=file", "+robot.servo_overrides.max_velocity=2.0943951023931953"]


def test_the_files_own_actuators_give_the_same_servos_as_the_profile(claw_dir: Path) -> None:
    """servo: file with <position> actuators of the XM430 profile's numbers compiles to the profile's actuators."""
    from dexspec.compile.model import build, build_model
    from dexspec.schema.loader import load_spec

    a = build_model(load_spec(claw_dir / CLAW4, require_demos=False))  # the profile's servos, before the edit
    _with_actuators(claw_dir, '<position joint="{joint}" kp="4" kv="0.3" forcerange="-3 3" ctrlrange="-9 9"/>')
    assert _errors(claw_dir, *FILE_SERVO) == []
    own = load_spec(claw_dir / CLAW4, FILE_SERVO, require_demos=False)
    b = build_model(own)
    assert a.nu == b.nu == 12
    for field in ("actuator_gainprm", "actuator_biasprm", "actuator_forcerange", "actuator_ctrlrange"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    parts = build(own).robot
    assert np.allclose(parts.profile_velocity, 2 * math.pi / 3) and np.allclose(parts.max_torque, 3.0)
    (hw,) = _errors(claw_dir, *FILE_SERVO, "backend=hardware")
    assert "the hardware backend for claw4.xml is not available yet" in hw


@pytest.mark.parametrize(
    ("line", "overrides", "expected"),
    [
        ('<motor joint="{joint}" gear="1"/>', FILE_SERVO, "actuator '#0' is not a PD position servo"),
        ('<position joint="{joint}" kp="4"/>', FILE_SERVO, "actuator '#0' has no forcerange"),
        ('<position joint="{joint}" kp="4" forcerange="-3 3"/>', FILE_SERVO[:1], "needs robot.servo_overrides"),
    ],
    ids=["motor", "no_force_limit", "no_speed"],
)
def test_unusable_file_actuators_are_one_line(claw_dir: Path, line: str, overrides: list, expected: str) -> None:
    _with_actuators(claw_dir, line)
    errors = _errors(claw_dir, *overrides)
    assert expected in errors[0] and all("\n" not in e for e in errors), errors
    assert len(errors) == (1 if "needs" in expected else 12)  # one line per actuator


@pytest.mark.parametrize(
    ("include", "expected"),
    [("../../outside.xml", "lies outside the object's folder"), ("claw4.xml", "includes loop")],
    ids=["include_escape", "include_loop"],
)
def test_hostile_includes_are_one_line_and_never_read(claw_dir: Path, include: str, expected: str) -> None:
    from dexspec.schema.robot_description import RobotDescriptionError, read_joints

    (claw_dir.parent / "outside.xml").write_text(
        '<mujoco><worldbody><body><joint name="x"/></body></worldbody></mujoco>'
    )
    xml = claw_dir / "assets" / "claw4.xml"
    xml.write_text(xml.read_text().replace("  </worldbody>", f'    <include file="{include}"/>\n  </worldbody>'))
    (error,) = _errors(claw_dir)
    assert expected in error and "\n" not in error
    stat = xml.stat()
    with pytest.raises(RobotDescriptionError):  # the description (hardware reads it too) refuses it alike
        read_joints(str(xml), stat.st_mtime_ns, stat.st_size)
