"""SIGTERM, SIGHUP and SIGQUIT during a hardware run: the latched safety stop (torque off, confirmed), then exit
128 + signum with one line, also when the signal lands halfway through writing a packet. (The same signals sent to
a `dexspec run` from outside, with the emulator in another process: `test_kill_on_pty.py`.)"""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from dexspec.hardware.driver.safety import SafetyStop
from dexspec.hardware.driver.task import HardwareTask
from hardware.hardware_helpers import hw_spec


def _is_torque_on(packet: bytes) -> bool:
    """FF FF FD 00 | ID | LEN LEN | WRITE | 64 0 | 1 ...: a Torque Enable = 1 write."""
    return len(packet) > 10 and packet[7] == 0x03 and packet[8:10] == bytes([64, 0]) and packet[10] == 1


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT])
def test_a_stop_signal_during_a_torque_on_write_ends_torque_off(signum, capsys):
    """Seen in the 20-trial kill test: the latch the handler sets refused the handler's own confirmation reads."""
    task = HardwareTask(hw_spec())
    emu, link = task.emulator, task.bus._port.ser
    real_write = link.write

    def signal_inside_the_torque_on(data):
        data = bytes(data)
        if _is_torque_on(data) and task.signals.received is None:
            real_write(data[: len(data) // 2])
            os.kill(os.getpid(), signum)
        return real_write(data)

    link.write = signal_inside_the_torque_on
    try:
        with pytest.raises(SystemExit) as info:
            task.reset(seed=0)
        assert info.value.code == 128 + signum
        assert not any(emu.torque_enabled().values())
        name = signal.Signals(signum).name
        assert (
            f"stopped: {name} received; torque is off on every servo (confirmed by a read)" in capsys.readouterr().err
        )
    finally:
        task.close()
    assert not any(emu.stop().values())


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT])
def test_a_stop_signal_mid_packet_ends_with_every_servo_torque_off(signum, capsys):
    before = signal.getsignal(signum)
    task = HardwareTask(hw_spec())
    emu, link = task.emulator, task.bus._port.ser  # the in-process link: we see every write
    real_write = link.write
    writes = {"n": 0}

    def half_a_packet_then_the_signal(data):
        writes["n"] += 1
        if writes["n"] == 5:  # the fifth write of the episode: inside an SDK transaction (port busy)
            data = bytes(data)
            real_write(data[: len(data) // 2])
            os.kill(os.getpid(), signum)  # the handler runs here, before the packet's second half is written
        return real_write(data)

    try:
        task.reset(seed=0)
        assert any(emu.torque_enabled().values())
        link.write = half_a_packet_then_the_signal
        with pytest.raises(SystemExit) as info:
            for _ in range(20):
                task.step(np.zeros(task.action_size))
        assert info.value.code == 128 + signum
        assert not any(emu.torque_enabled().values())
        name = signal.Signals(signum).name
        err = capsys.readouterr().err
        assert f"stopped: {name} received; torque is off on every servo (confirmed by a read)" in err
        with pytest.raises(SafetyStop, match=f"{name} received"):  # latched, as a watchdog trip is
            task.safety.command(task.safety.reference())
    finally:
        task.close()
    assert not any(emu.stop().values())
    assert signal.getsignal(signum) == before  # handed back when the run's task closed


def test_the_handlers_are_installed_only_while_a_hardware_task_is_open():
    task = HardwareTask(hw_spec())
    try:
        assert signal.getsignal(signal.SIGTERM) == task.signals._handle
    finally:
        task.close()
    assert signal.getsignal(signal.SIGTERM) != task.signals._handle


HANGING_STOP = """
import sys, time
from dexspec.hardware.driver.task import HardwareTask
from dexspec.schema.loader import load_spec
spec = load_spec(sys.argv[1], ["backend=hardware", "+hardware.port='emulator://first_order?lockstep=1'"])
task = HardwareTask(spec)
task.bus.confirm_torque_off = lambda tries=5: time.sleep(3600)  # a stop that hangs (a port that blocks)
print("ready", flush=True)
time.sleep(3600)
"""


def test_a_second_signal_ends_a_stop_that_hangs():
    import subprocess
    import sys

    from conftest import SPECS

    child = subprocess.Popen(
        [sys.executable, "-c", HANGING_STOP, str(SPECS / "valve_npg.yaml")], stdout=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout.readline().strip() == "ready"
        child.send_signal(signal.SIGTERM)  # the stop starts, and hangs in its confirmation
        time.sleep(0.5)
        child.send_signal(signal.SIGTERM)  # a person insists
        assert child.wait(timeout=60) == 128 + signal.SIGTERM  # hang guard: the stop alone would take an hour
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
