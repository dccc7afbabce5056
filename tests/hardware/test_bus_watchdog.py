"""The servos' own Bus Watchdog (98): armed at every run, and emulated as the X-series e-manual describes it.

Expiry halts a servo where it is (goal := present position), reads -1 and refuses goals with a range error until 0 is
written; torque stays on. A run arms it before any torque and clears it again before each episode's first goal.
"""

from __future__ import annotations

import time

import numpy as np

from dexspec.hardware import protocol as P
from dexspec.hardware.driver.bus import DynamixelBus, bus_watchdog_units
from dexspec.hardware.driver.task import HardwareTask
from dexspec.hardware.emulator import Emulator
from hardware.hardware_helpers import hw_spec

T = P.XTable


def test_the_period_is_the_spec_watchdog_timeout_in_20_ms_units():
    assert bus_watchdog_units(0.2) == 10  # valve_hw: 200 ms (no float rounding up to 11)
    assert bus_watchdog_units(0.05) == 3 and bus_watchdog_units(0.001) == 1 and bus_watchdog_units(60.0) == 127


def test_an_expired_servo_halts_refuses_goals_and_keeps_torque_until_cleared():
    """Wall-clock servos (not lockstep) behind the in-process link: the test sends nothing for 10x the period."""
    spec = hw_spec()
    emu = Emulator(spec, plant="first_order", link="inproc")
    bus = DynamixelBus(spec, emu.start(), latency_ms=5.0)
    bus.open()
    try:
        bus.bus_watchdog_units = 1  # 20 ms
        assert bus.arm_bus_watchdog() == []
        assert set(emu.bus_watchdogs().values()) == {1}
        assert bus.set_torque(bus.ids, True) == []
        start = bus.read_state().positions
        bus.write_goals(start + 0.5)  # a move in progress when the host falls silent
        time.sleep(0.2)
        assert bus.read(10, T.BUS_WATCHDOG) == -1  # expired before this packet was handled
        moved = emu.joint_positions()
        assert np.allclose([emu.goal_radians(i) for i in bus.ids], moved, atol=2 * P.RAD_PER_TICK)
        assert all(emu.torque_enabled()[i] for i in bus.ids)  # it halts, it does not go limp
        assert not bus.write(10, T.GOAL_POSITION, 2048, retries=1)  # range error
        assert not bus.write(10, T.BUS_WATCHDOG, 5, retries=1)  # only 0 clears an expiry
        bus.rearm_bus_watchdog()
        assert set(emu.bus_watchdogs().values()) == {1}
        assert bus.write(10, T.GOAL_POSITION, 2048)
    finally:
        bus.close()
        emu.stop()


def test_a_run_arms_every_servo_and_each_reset_clears_an_expiry():
    task = HardwareTask(hw_spec())
    emu = task.emulator
    try:
        assert set(emu.bus_watchdogs().values()) == {10}  # hardware.safety.watchdog_timeout 200 ms
        task.reset(seed=0)
        for s in emu.servos.values():  # as if the servos had halted while the policy was updated
            s.put(T.BUS_WATCHDOG, P.BUS_WATCHDOG_EXPIRED)
        task.reset(seed=1)  # would fail to reach its pose if the goals were refused
        assert set(emu.bus_watchdogs().values()) == {10}
    finally:
        task.close()


def test_a_reboot_clears_the_watchdog_and_the_run_arms_it_again():
    task = HardwareTask(hw_spec())
    emu = task.emulator
    try:
        task.reset(seed=0)
        emu.faults.reboot_ids, emu.faults.reboot_after_goals = {21}, 0  # servo 21 reboots during the episode
        for _ in range(10):
            task.step(np.zeros(task.action_size))
        assert task.reboots == [21]
        assert emu.bus_watchdogs()[21] == 10
    finally:
        task.close()
