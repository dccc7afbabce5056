"""Emulator port URLs: one parser, so `validate --hardware` and `run` accept and refuse the same URLs, in one line;
and a servo of the wrong model stops `run` before any torque, as it fails the preflight."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.hardware.driver.preflight import run_preflight
from dexspec.hardware.ports import parse_emulator_url
from hardware.hardware_helpers import hw_spec

VALVE_HW = str(SPECS / "valve_hw.yaml")
TINY = ["algorithm.iterations=1", "algorithm.trajectories_per_iter=1", "algorithm.horizon=2", "evaluation.rollouts=1"]
BAD = {
    "nosuch=1": "unknown emulator fault 'nosuch' (expected one of: missing, overload",
    "drop=abc": "drop: expected a rate between 0 and 1, got 'abc'",
    "drop=1.5": "drop: expected a rate between 0 and 1, got '1.5'",
    "late=0.2:soon": "late: expected RATE:SECONDS with SECONDS >= 0 (e.g. late=0.3:0.05), got 'soon'",
    "missing=99": "missing: servo 99 is not on this bus (hardware.motor_ids and object_motor_id: 10, 11,",
    "bias=11": "bias: expected ID:RAD[,ID:RAD...], got '11'",
    "model=11:XM": "model: expected ID:MODEL_NUMBER (whole numbers), got 'XM'",
    "dead=maybe": "dead: expected 1 or 0, got 'maybe'",
    # a uint16 register: 66566 would wrap to 1030 on the wire and pass the model check it was meant to fail
    "model=10:66566": "model: expected a model number in 0..65535 (a uint16), got '66566'",
    "model=10:-1": "model: expected a model number in 0..65535 (a uint16), got '-1'",
    # a key given twice used to keep only its last value (one missing servo where the URL names two)
    "missing=10&missing=11": "missing: given 2 times, expected it once (several servos go in one value: missing=10,11)",
    "drop=0.1&drop=0.2": "drop: given 2 times, expected it once",
    "lockstep=1&drop=0.1": "lockstep: given 2 times, expected it once",
    "bias=10:0.1,10:0.2": "bias: servo 10 is given twice, expected one ID:RAD per servo",
    "bias=10:1e308": "bias: expected an offset in [-pi, pi] rad (half a turn), got '1e308'",
    "bias=10:-3.5": "bias: expected an offset in [-pi, pi] rad (half a turn), got '-3.5'",
}


def _port(query: str) -> str:
    return f"emulator://first_order?lockstep=1&{query}"


@pytest.mark.parametrize("query", BAD)
def test_the_parser_names_the_key_and_what_it_expects(query):
    with pytest.raises(ValueError) as info:  # an EmulatorURLError: also a TaskError, one line in the CLI
        parse_emulator_url(_port(query), [10, 11, 12, 20, 21, 22, 30, 31, 32, 50])
    message = str(info.value)
    assert message.startswith(f"hardware.port '{_port(query)}': ") and BAD[query] in message
    assert "\n" not in message


def test_several_servos_in_one_value_are_all_kept():
    _, faults, _ = parse_emulator_url(_port("missing=10,11&bias=10:3.1,11:-0.5&model=12:65535"), None)
    assert faults.missing_ids == {10, 11}
    assert faults.position_bias == {10: 3.1, 11: -0.5} and faults.wrong_model == {12: 65535}


@pytest.mark.parametrize("query", ["model=10:66566", "missing=10&missing=11", "bias=10:1e308"])
def test_validate_hardware_refuses_the_fault_url_bugs_in_one_line(query, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["validate", "--hardware", VALVE_HW, f"hardware.port='{_port(query)}'"])
    assert result.exit_code == 1, result.output
    assert BAD[query] in result.output and "Traceback" not in result.output


@pytest.mark.parametrize("query", ["nosuch=1", "drop=abc", "missing=99"])
def test_validate_hardware_and_run_refuse_a_bad_url_with_the_same_line(query, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    override = f"hardware.port='{_port(query)}'"
    (problem,) = run_preflight(hw_spec(port=_port(query)))
    assert problem.startswith(f"hardware.port '{_port(query)}': ") and BAD[query] in problem
    runner = CliRunner()
    validate = runner.invoke(app, ["validate", "--hardware", VALVE_HW, override])
    run = runner.invoke(app, ["run", VALVE_HW, override, *TINY, "--quiet"])
    for result in (validate, run):
        assert result.exit_code == 1, result.output
        assert problem in result.output, result.output
        assert "Traceback" not in result.output and isinstance(result.exception, SystemExit)
    assert not (tmp_path / "outputs").exists()  # refused before Hydra made a run folder


def test_a_wrong_servo_model_stops_run_before_any_torque(tmp_path, monkeypatch):
    from dexspec.hardware import emulator as emulator_module

    started = []
    real_start = emulator_module.Emulator.start

    def spy(self):  # keep a handle on the emulator the run starts, to read what it received
        started.append(self)
        return real_start(self)

    monkeypatch.setattr(emulator_module.Emulator, "start", spy)
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["run", VALVE_HW, f"hardware.port='{_port('model=11:1234')}'", *TINY, "--quiet"])
    assert result.exit_code == 1, result.output
    assert "servo id 11 (joint f0_mid) reports model number 1234 (unknown), expected 1030 (XM430-W210)" in result.output
    assert "Traceback" not in result.output
    # no checkpoint exists: the way on is to start the folder over once the servo is fixed (tests/cli/test_dead_end)
    assert "fix the cause, then start the run over with: dexspec run --resume" in result.output
    (emu,) = started
    assert emu.torque_log == [] and emu.goal_log == []  # nothing was switched on or moved
    assert not any(Path(tmp_path, "outputs").rglob("latest.pt"))


def test_demos_record_refuses_a_bad_url_in_one_line(tmp_path):
    query = "drop=abc"
    result = CliRunner().invoke(
        app, ["demos", "record", VALVE_HW, f"hardware.port='{_port(query)}'", "--n", "1", "--out", str(tmp_path / "d")]
    )
    assert result.exit_code == 1, result.output
    assert f"recording stopped: hardware.port '{_port(query)}': {BAD[query]}" in result.output
    assert isinstance(result.exception, SystemExit)
