"""`dexspec validate | show | schema` as a user runs them: exit codes, messages, no traceback, no torch/MuJoCo."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml
from conftest import REPO, SPECS
from typer.testing import CliRunner

from dexspec.cli import app

runner = CliRunner()


def run(*args: str):
    result = runner.invoke(app, list(args))
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result


@pytest.fixture
def scratch(tmp_path: Path) -> Path:
    """A copy of specs/ (never write into the shared specs/ folder: other tests glob it)."""
    root = tmp_path / "specs"
    shutil.copytree(SPECS, root, ignore=shutil.ignore_patterns("demos"))
    return root


@pytest.fixture
def bad_spec(scratch: Path) -> Path:
    path = scratch / "bad.yaml"  # next to valve_npg so the defaults list resolves
    path.write_text(
        "defaults:\n  - valve_npg\n  - _self_\nname: bad\nalgorithm:\n  stepsize: 0.1\ngoal:\n  angle: 180dg\n"
    )
    return path


@pytest.mark.slow
def test_validate_all_shipped_specs_exit_0() -> None:
    shipped = sorted(str(p) for p in SPECS.glob("*.yaml"))
    result = run("validate", *shipped)
    assert result.exit_code == 0, result.output
    assert [line.split()[-1] for line in result.stdout.splitlines()] == shipped


def test_validate_invalid_spec_exit_1_with_positions(bad_spec: Path) -> None:
    result = run("validate", str(bad_spec))
    assert result.exit_code == 1
    lines = [line for line in result.stderr.splitlines() if line]
    assert [":".join(line.split(":")[1:3]) + " " + line.split(": ")[1] for line in lines] == [
        "6:3 algorithm.stepsize",
        "8:10 goal.angle",
    ]
    assert "did you mean 'step_size'?" in lines[0]
    assert "Traceback" not in result.output


def test_validate_json(bad_spec: Path) -> None:
    result = run("validate", "--json", str(bad_spec), str(SPECS / "valve_npg.yaml"))
    assert result.exit_code == 1
    data = json.loads(result.stdout)
    assert data["valid"] is False
    bad, good = data["specs"]
    assert (bad["valid"], good["valid"]) == (False, True)
    assert [(p["line"], p["col"], p["path"]) for p in bad["problems"]] == [
        (6, 3, "algorithm.stepsize"),
        (8, 10, "goal.angle"),
    ]


def test_validate_overrides_and_bad_override() -> None:
    assert run("validate", str(SPECS / "valve_npg.yaml"), "reward=r3", "sim2real=C").exit_code == 0
    result = run("validate", str(SPECS / "valve_npg.yaml"), "reward=r9")
    assert result.exit_code == 1
    assert result.stderr.startswith("override 'reward=r9': reward: no option 'r9' in config group 'reward'")


def test_validate_usage_errors_exit_2() -> None:
    result = run("validate", "specs/does_not_exist.yaml")
    assert result.exit_code == 2 and "no such spec file" in result.stderr
    assert run("validate").exit_code == 2
    assert run("validate", "reward=r3").exit_code == 2


def test_validate_strict_makes_missing_demos_an_error(scratch: Path) -> None:
    path = str(scratch / "valve_dapg.yaml")  # the scratch copy has no demos/ folder
    lenient = run("validate", path)
    assert lenient.exit_code == 0 and "warning: algorithm.dapg.demos" in lenient.stderr
    strict = run("validate", "--strict", path)
    assert strict.exit_code == 1 and "does not exist" in strict.stderr


def test_validate_hardware_flag_runs_or_reports_preflight() -> None:
    result = run("validate", "--hardware", str(SPECS / "valve_npg.yaml"))
    try:
        import dexspec.hardware.driver.preflight  # noqa: F401
    except ImportError:
        assert result.exit_code == 0 and "hardware preflight not available" in result.stderr
    else:
        assert result.exit_code in (0, 1) and "Traceback" not in result.output


def test_show_resolves_overrides_with_units() -> None:
    result = run("show", str(SPECS / "valve_npg.yaml"), "reward=r3")
    assert result.exit_code == 0, result.output
    data = yaml.safe_load(result.stdout)
    assert data["reward"]["velocity_cost"] == {"term": "joint_velocity_norm", "weight": -1.0}
    assert set(data["reward"]) == {"angle_error", "near_bonus", "close_bonus", "velocity_cost"}
    assert (data["goal"]["angle"], data["success"]["threshold"], data["robot"]["control_rate"]) == (
        "180deg",
        "20deg",
        "10Hz",
    )
    assert data["evaluation"]["rollouts"] == 10  # defaults are filled in


def test_show_json_and_errors(bad_spec: Path) -> None:
    result = run("show", "--json", str(SPECS / "door_npg.yaml"))
    assert json.loads(result.stdout)["success"]["criterion"] == "any_above"
    bad = run("show", str(bad_spec))
    assert bad.exit_code == 1 and "algorithm.stepsize" in bad.stderr and "Traceback" not in bad.output
    assert run("show", str(SPECS / "valve_npg.yaml"), str(SPECS / "box_npg.yaml")).exit_code == 2


def test_schema_command_prints_a_valid_schema(tmp_path: Path) -> None:
    result = run("schema")
    schema = json.loads(result.stdout)
    jsonschema.Draft202012Validator.check_schema(schema)
    assert "180deg" in json.dumps(schema["$defs"]["Goal"])  # unit strings are documented and accepted
    out = tmp_path / "s.json"
    assert run("schema", "--editor", "--section", "reward", "-o", str(out)).exit_code == 0
    assert json.loads(out.read_text())["additionalProperties"] == {"$ref": "#/$defs/RewardTerm"}
    assert run("schema", "--section", "nope").exit_code == 2


def test_help_has_examples() -> None:
    for command in ("validate", "show", "schema"):
        result = run(command, "--help")
        assert result.exit_code == 0 and "Examples:" in result.stdout and "dexspec " + command in result.stdout


@pytest.mark.slow
def test_validate_subprocess_imports_neither_torch_nor_mujoco_nor_numpy() -> None:
    """`dexspec validate` stays near a second: no numeric or simulator library is imported (numpy alone is 0.15 s)."""
    code = (
        "import sys\n"
        "from dexspec.cli import app\n"
        "try:\n"
        f"    app(['validate', {str(SPECS / 'valve_dapg.yaml')!r}])\n"
        "except SystemExit as e:\n"
        "    code = e.code\n"
        "heavy = ('torch', 'mujoco', 'dm_control', 'numpy', 'gymnasium')\n"
        "heavy = sorted(m for m in sys.modules if m.split('.')[0] in heavy)\n"
        "print('EXIT', code, 'HEAVY', heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert "EXIT 0 HEAVY []" in out.stdout, out.stdout + out.stderr


def test_console_script_exit_codes_and_no_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: x\nobservation: {terms: [joint_angles\n")
    main = "import sys; from dexspec.cli import main; sys.argv[0] = 'dexspec'; main()"
    out = subprocess.run(
        [sys.executable, "-c", main, "validate", str(bad)], capture_output=True, text=True, cwd=REPO, timeout=120
    )
    assert out.returncode == 1, out.stderr
    assert "Traceback" not in out.stderr and "broken.yaml:3:1: invalid YAML" in out.stderr


def test_validate_hardware_against_the_emulator_prints_the_robot_time_estimate() -> None:
    result = run(
        "validate",
        "--hardware",
        str(SPECS / "valve_hw.yaml"),
        "hardware.port=emulator://first_order",
        "algorithm.iterations=10",
    )
    assert result.exit_code == 0, result.output
    line = next(line for line in result.stdout.splitlines() if "robot time for the whole run" in line)
    hours = float(line.split("robot time for the whole run:", 1)[1].split()[0]) / 60  # "... : 123.4 min ..."
    # 10 iterations x 150 trajectories x 40 steps x 0.1 s = 1.67 h of motion, plus the resets
    assert 1.6 < hours < 10.0


def test_validate_hardware_fails_clearly_without_a_robot() -> None:
    result = run("validate", "--hardware", str(SPECS / "valve_hw.yaml"), "hardware.port=/dev/dexspec-no-such-port")
    assert result.exit_code == 1
    assert "cannot open port /dev/dexspec-no-such-port" in result.stderr


@pytest.mark.parametrize("command", ["validate", "show"])
def test_a_schema_field_is_overridable_without_a_plus(command: str) -> None:
    valve = str(SPECS / "valve_npg.yaml")
    result = run(command, valve, "evaluation.stop_when_trained=false", "randomization.friction=[0.8,1.2]")
    assert result.exit_code == 0, result.output
    if command == "show":
        shown = yaml.safe_load(result.stdout)
        assert shown["evaluation"]["stop_when_trained"] is False and shown["randomization"]["friction"] == [0.8, 1.2]
    for kept in ("+evaluation.stop_when_trained=false", "++evaluation.rollouts=3"):
        assert run(command, valve, kept).exit_code == 0, kept
    typo = run(command, valve, "evaluation.stop_when_traind=false")
    assert typo.exit_code == 1
    assert "unknown field 'stop_when_traind'; did you mean 'stop_when_trained'?" in typo.stderr


def test_emulator_port_with_faults_validates_unquoted() -> None:
    hw = str(SPECS / "valve_hw.yaml")
    result = run("show", hw, "hardware.port=emulator://first_order?missing=21")
    assert result.exit_code == 0, result.output
    assert yaml.safe_load(result.stdout)["hardware"]["port"] == "emulator://first_order?missing=21"


def _schema_paths(model, prefix: str = "") -> list[str]:
    """Every field of the schema as a dotted path (``*`` for a mapping key, ``[]`` for list items); ranges
    ([low, high]) are one field. Written independently of dexspec.schema.overridable on purpose."""
    import typing

    from pydantic import BaseModel

    from dexspec.schema.models import Range

    def strip(tp):
        while True:
            if typing.get_origin(tp) is typing.Annotated:
                tp = typing.get_args(tp)[0]
            elif type(None) in typing.get_args(tp):
                tp = next(a for a in typing.get_args(tp) if a is not type(None))
            else:
                return tp

    def is_model(tp) -> bool:
        return isinstance(tp, type) and issubclass(tp, BaseModel) and not issubclass(tp, Range)

    out = []
    for name, info in model.model_fields.items():
        path, tp = f"{prefix}{name}", strip(info.annotation)
        out.append(path)
        if is_model(tp):
            out.remove(path)
            out += _schema_paths(tp, f"{path}.")
        elif typing.get_origin(tp) is dict and is_model(strip(typing.get_args(tp)[1])):
            out += _schema_paths(strip(typing.get_args(tp)[1]), f"{path}.*.")
        elif typing.get_origin(tp) is list and is_model(strip(typing.get_args(tp)[0])):
            out += _schema_paths(strip(typing.get_args(tp)[0]), f"{path}[].")
    return out


def test_show_overrides_lists_groups_and_every_schema_field() -> None:
    import re

    from dexspec.schema.models import Spec

    result = run("show", str(SPECS / "valve_npg.yaml"), "--overrides", "reward=r3", "algorithm.step_size=0.07")
    assert result.exit_code == 0, result.output
    text = result.stdout
    assert "  reward=  door | door_literal | r1 | r2 | *r3 | valve" in text
    assert "  action=  acceleration | *position | torque | torque_rate | velocity" in text
    assert "  sim2real=  A | B | C | *none" in text
    assert re.search(r"hydra/launcher=.*joblib.*slurm", text)
    rows = {line.split()[0]: line.split() for line in text.split("fields")[1].splitlines()[2:] if line.strip()}
    shown = {re.sub(r"<\w+>", "*", path) for path in rows}
    shown |= {p.removesuffix(".type") for p in shown if p.endswith(".type")}  # robot, object: by type
    expected = _schema_paths(Spec)
    assert len(expected) > 60 and [p for p in expected if p not in shown] == []
    # type, unit, default, current: step_size changed by the override, the goal with its unit
    assert rows["algorithm.step_size"][1:6] == ["float", ">", "0", "0.05", "0.07"]
    assert rows["goal.angle"][1:6] == ["angle", "rad", "(or", "deg)", "180deg"]
    assert rows["evaluation.stop_when_trained"][1:4] == ["bool", "true", "true"]
    data = json.loads(run("show", str(SPECS / "valve_npg.yaml"), "--overrides", "--json").stdout)
    assert {g["group"] for g in data["groups"]} >= {"reward", "action", "sim2real", "hydra/launcher"}
    step = next(f for f in data["fields"] if f["path"] == "algorithm.step_size")
    assert (step["type"], step["default"], step["current"]) == ("float > 0", "0.05", "0.1")


def test_valve_fields_on_a_box_are_errors_naming_both_overrides() -> None:
    result = CliRunner().invoke(
        app, ["validate", str(SPECS / "box_npg.yaml"), "object.material=foam", "object.spokes=5"]
    )
    assert result.exit_code == 1
    for field in ("object.material", "object.spokes"):
        assert f"{field}: unknown field" in result.output
    assert result.output.count("belongs to type valve, this section is type box") == 2
