"""Kinesthetic demo recording against the emulator, with a scripted person moving the limp fingers."""

from __future__ import annotations

import io

import numpy as np
import pytest

from dexspec.demos.format import read_demos
from dexspec.hardware.driver.record import KeyboardOperator, ScriptedOperator, record_demos
from dexspec.hardware.driver.task import HardwareTask
from hardware.hardware_helpers import hw_spec


def _person(emu, start: np.ndarray):
    """While the fingers are limp: swings every finger by 0.3 rad and turns the valve a little every packet."""
    t_off: list[float] = []

    def move(t: float, q: np.ndarray, obj: float) -> tuple[np.ndarray, float]:
        if any(emu.servos[i].torque for i in emu.ids):
            return q, obj  # hands off while the robot moves
        if not t_off:
            t_off.append(t)
        s = t - t_off[0]
        # swing every joint inside ROBEL's ranges (the start pose's tip joint is 0.07 rad from its limit)
        return start + np.tile([0.3, 0.14, 0.06], 3) * np.sin(2 * np.pi * s / 1.5), obj + 0.05

    return move


@pytest.mark.slow
def test_recorded_demo_file_is_valid_and_matches_what_the_person_did(tmp_path):
    spec = hw_spec()  # lockstep emulator: a loaded CI host cannot trip the watchdog
    task = HardwareTask(spec)
    emu = task.emulator
    out = tmp_path / "demos.mcap"
    try:
        task.reset(seed=0)
        emu.person = _person(emu, task.resetter.start_pose)
        episodes = record_demos(spec, 2, out, operator=ScriptedOperator(12), task=task)
        assert not any(emu.torque_enabled()[i] for i in emu.ids)  # fingers left limp, torque off
    finally:
        task.close()
    meta, demos = read_demos(out)
    assert meta["n_demos"] == 2 and meta["source"] == "kinesthetic"
    assert meta["observation_size"] == task.observation_size and meta["action_size"] == 9
    assert len(demos) == 2 and all(len(d.actions) == 12 for d in demos)
    for ep, saved in zip(episodes, demos, strict=True):
        np.testing.assert_allclose(saved.actions, ep.actions)
        # position mode: each action commands the next recorded pose; the person swung the fingers
        low, high = task.core.mapper.low, task.core.mapper.high
        commanded = low + (saved.actions + 1) / 2 * (high - low)
        q = saved.observations[:, :9]  # joint_angles come first in the valve spec
        np.testing.assert_allclose(commanded[:-1], q[1:], atol=1e-9)
        assert np.ptp(q[:, 1]) > 0.2
        theta = saved.observations[:, 9]  # object_angle: the person turned the free valve
        assert theta[-1] > theta[0] + 0.1


def test_keyboard_operator_start_stop_quit():
    op = KeyboardOperator(stream=io.StringIO("\n\nq\n"), out=io.StringIO())
    assert op.wait_start(0, 2) is True
    import time

    time.sleep(0.05)
    assert op.should_stop(0, 0) is True
    assert op.wait_start(1, 2) is False


@pytest.mark.slow
def test_reset_that_cannot_reach_its_pose_stops_and_asks_a_person():
    from dexspec.hardware.driver.reset import ResetFailed

    task = HardwareTask(hw_spec("+hardware.safety.reset_retries=1"))
    emu = task.emulator
    # somebody keeps turning the valve whenever its servo lets go
    emu.person = lambda t, q, obj: (q, obj + 0.05)
    try:
        try:
            task.reset(seed=0)
            raise AssertionError("reset should have failed")
        except ResetFailed as exc:
            assert "after 2 attempts" in str(exc) and "Please put the fingers and the object back" in str(exc)
        assert not any(emu.torque_enabled().values())
    finally:
        task.close()
    assert not any(emu.stop().values())


@pytest.mark.slow
def test_demos_record_cli_with_keyboard_input(tmp_path):
    from typer.testing import CliRunner

    from dexspec.cli import app

    out = tmp_path / "kinesthetic.mcap"
    from conftest import SPECS

    result = CliRunner().invoke(
        app,
        [
            "demos",
            "record",
            str(SPECS / "valve_npg.yaml"),
            "backend=hardware",
            "+hardware.port='emulator://first_order?lockstep=1'",
            "--n",
            "2",
            "--out",
            str(out),
        ],
        input="\n\nq\n",
    )  # start demo 1, stop it, quit before demo 2
    assert result.exit_code == 0, result.output
    assert "wrote 1 demos" in result.output
    meta, demos = read_demos(out)
    assert meta["n_demos"] == 1 and len(demos) == 1
