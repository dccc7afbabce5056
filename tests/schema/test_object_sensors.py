"""On hardware an MJCF object's state joint needs a sensor (``object.sensors``): refused in one line, naming the
joint, when nothing measures it (a free object: nothing can), and the declared servo is the one the bus reads."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import SPECS

HW = ["backend=hardware", "+hardware.port=emulator://first_order"]
SLIDE = "+object.sensors={slide:{dynamixel_id:60,metres_per_rad:1cm}}"


def _errors(name: str, *overrides: str) -> list[str]:
    from dexspec.cli.spec_cmds import model_check
    from dexspec.schema.loader import check_spec

    result = check_spec(SPECS / name, [*HW, *overrides], model_check=model_check)
    return [str(p) for p in result.problems if p.severity == "error"]


@pytest.mark.parametrize(
    ("name", "overrides", "expected"),
    [
        ("slider_npg.yaml", [], "object.sensors: on hardware nothing measures the state joint 'slide'"),
        ("cube_reorient_npg.yaml", [], "nothing measures the state joint 'cube'"),
        (
            "cube_reorient_npg.yaml",
            ["+object.sensors={cube:{dynamixel_id:60}}"],
            "object.joint: joint 'cube' in cube.xml is a free joint: on hardware nothing measures a free object's pose",
        ),
        ("slider_npg.yaml", ["+object.sensors={slide:{dynamixel_id:60}}"], "is a slide: its servo reads it through"),
        ("slider_npg.yaml", ["+object.sensors={slide:{dynamixel_id:11,metres_per_rad:1cm}}"], "also a finger motor"),
        ("slider_npg.yaml", [SLIDE, "+object.sensors.bar={dynamixel_id:61}"], "'bar' is not the state joint 'slide'"),
    ],
    ids=["slide_unmeasured", "free_unmeasured", "free_with_servo", "slide_no_scale", "finger_id", "not_state_joint"],
)
def test_unmeasured_object_state_is_one_line(name: str, overrides: list[str], expected: str) -> None:
    errors = _errors(name, *overrides)
    assert len(errors) == 1 and expected in errors[0], errors
    assert "\n" not in errors[0]


def test_a_declared_sensor_validates_and_is_the_object_servo() -> None:
    from dexspec.hardware.section import hardware_section, object_scale
    from tests.conftest import load

    assert _errors("slider_npg.yaml", SLIDE) == []
    spec = load("slider_npg.yaml", *HW, SLIDE)
    assert hardware_section(spec).object_motor_id == 60 and object_scale(spec) == pytest.approx(0.01)
    valve = load("valve_hw.yaml")
    assert hardware_section(valve).object_motor_id == 50 and object_scale(valve) == 1.0
    assert "sensors" not in load("slider_npg.yaml").object.model_dump()  # sim specs resolve as before


def test_validate_hardware_cli_refuses_the_unmeasured_slide() -> None:
    dexspec = str(Path(sys.executable).with_name("dexspec"))
    out = subprocess.run(
        [dexspec, "validate", "--hardware", str(SPECS / "slider_npg.yaml"), *HW], capture_output=True, text=True
    )
    assert out.returncode == 1, out.stderr
    lines = [line for line in out.stderr.splitlines() if "object.sensors" in line]
    assert len(lines) == 1 and "nothing measures the state joint 'slide'" in lines[0], out.stderr
