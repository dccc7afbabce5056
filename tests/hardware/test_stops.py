"""Safety stops latch, every stop path leaves every servo torque-off, and lockstep tests do not feel host load."""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np
import pytest

from dexspec.hardware.driver.safety import SafetyStop
from dexspec.hardware.driver.task import HardwareTask
from hardware.hardware_helpers import hw_spec


def _torque_ons_after(emu, t: float) -> list[int]:
    return [i for when, i, on in emu.torque_log if on and when >= t]


def _wait_for(condition, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "condition not reached"
        time.sleep(0.002)


def test_a_watchdog_trip_during_a_reset_is_latched_and_the_retry_enables_no_torque():
    """The reported case: the watchdog cuts torque while the reset switches it on; the retry must not re-arm it."""
    task = HardwareTask(hw_spec())
    emu, bus = task.emulator, task.bus
    set_torque = bus.set_torque
    calls = {"n": 0}

    def torque_on_while_the_bus_dies(ids, on):
        calls["n"] += 1
        if not (on and calls["n"] == 1):
            return set_torque(ids, on)
        emu.faults.dead = True  # replies stop reaching the host during the first torque-on: every write "fails"
        refused = set_torque(ids, on)
        _wait_for(lambda: task.safety.watchdog.tripped)
        emu.faults.dead = False  # the bus recovers: only the latch stands between the retry and torque-on
        return refused

    bus.set_torque = torque_on_while_the_bus_dies
    try:
        with pytest.raises(SafetyStop, match="watchdog.*torque is off"):
            task.reset(seed=0)
        tripped = task.safety.watchdog.tripped_at
        assert _torque_ons_after(emu, tripped) == []
        assert not any(emu.torque_enabled().values())
    finally:
        task.close()
    assert not any(emu.stop().values())


@pytest.mark.slow
def test_a_latched_stop_survives_resets_until_a_person_clears_it():
    task = HardwareTask(hw_spec())
    emu = task.emulator
    try:
        task.reset(seed=0)
        task.step(np.zeros(9))
        emu.faults.dead = True
        with pytest.raises(SafetyStop, match="watchdog"):
            task.step(np.zeros(9))
        emu.faults.dead = False  # the cable is back: nothing may switch torque on by itself
        t = time.monotonic()
        for _ in range(2):
            with pytest.raises(SafetyStop, match="Torque stays off until a person"):
                task.reset(seed=1)
        with pytest.raises(SafetyStop, match="Torque stays off"):
            task.bus.set_torque(task.bus.ids, True)  # not even a direct request to the bus
        with pytest.raises(SafetyStop, match="Torque stays off"):
            task.safety.command(np.zeros(9))
        assert _torque_ons_after(emu, t) == [] and not any(emu.torque_enabled().values())
        task.safety.clear_stop("cable reseated, robot checked")  # the explicit release
        task.reset(seed=1)
        assert all(emu.torque_enabled()[i] for i in emu.ids)
        assert any("stop cleared (cable reseated" in e for e in task.safety.events)
    finally:
        task.close()


def _normal_end(task):
    task.reset(seed=0)
    task.step(np.zeros(9))


def _watchdog(task):
    _normal_end(task)
    task.emulator.faults.dead = True
    task.step(np.zeros(9))


def _hardware_error(task):
    _normal_end(task)
    task.emulator.faults.overload_ids = {31}
    task.step(np.zeros(9))


def _impossible_reading(task):
    _normal_end(task)
    task.emulator.faults.position_bias = {22: 3.0}
    task.step(np.zeros(9))


def _reset_failed(task):
    task.emulator.person = lambda t, q, obj: (q, obj + 0.05)  # somebody keeps turning the valve
    task.reset(seed=0)


def _policy_crash(task):
    _normal_end(task)
    raise KeyboardInterrupt  # Ctrl-C, or an exception in the runtime, mid-episode


@pytest.mark.parametrize(
    "path", [_normal_end, _watchdog, _hardware_error, _impossible_reading, _reset_failed, _policy_crash]
)
@pytest.mark.slow
def test_every_stop_path_ends_with_torque_off_on_every_servo(path):
    task = HardwareTask(hw_spec("+hardware.safety.reset_retries=0"))
    emu = task.emulator
    try:
        path(task)
    except (SafetyStop, KeyboardInterrupt):
        pass
    finally:
        task.close()
    emu.stop()  # handles every byte the host sent: the state a real bus would be left in
    assert emu.torque_enabled() == {i: False for i in [*emu.ids, emu.object_id]}


@pytest.mark.realtime
def test_stop_handles_every_byte_the_host_sent_before_reporting_the_final_torque_state():
    """A plain (pty) emulator with a backlog: 10 kB of torque-on sync writes, then the final torque-off broadcast,
    written just before the host lets go of the port. A real bus ends torque-off; so must the emulator's report."""
    from dexspec.hardware import protocol as P
    from dexspec.hardware.emulator import Emulator

    spec = hw_spec(port="emulator://first_order")
    emu = Emulator(spec, plant="first_order")
    servos = [*emu.ids, emu.object_id]
    on = P.encode(
        P.BROADCAST_ID,
        P.SYNC_WRITE,
        P.u16(P.XTable.TORQUE_ENABLE.address) + P.u16(1) + bytes(b for i in servos for b in (i, 1)),
    )
    off = P.encode(P.BROADCAST_ID, P.WRITE, P.u16(P.XTable.TORQUE_ENABLE.address) + b"\x00")
    fd = os.open(emu.start(), os.O_RDWR | os.O_NOCTTY)
    try:
        backlog = on * (10_000 // len(on)) + off  # no packet of it asks for a reply
        while backlog:
            backlog = backlog[os.write(fd, backlog) :]
    finally:
        os.close(fd)
    final = emu.stop()
    assert emu.torque_enabled() == {i: False for i in servos}
    assert final == emu.final_torque == emu.torque_enabled()


@pytest.mark.slow
def test_lockstep_emulation_is_immune_to_a_starved_host():
    """Another thread holding the interpreter for 20 ms at a time (a loaded host, for the emulator's replies) does
    not make a fault-free lockstep run fail: no reply waits on a thread to be scheduled."""
    task = HardwareTask(hw_spec())
    stop = threading.Event()

    def hog() -> None:
        while not stop.is_set():
            pass

    interval = sys.getswitchinterval()
    hogger = threading.Thread(target=hog, daemon=True)
    try:
        sys.setswitchinterval(0.02)
        hogger.start()
        task.reset(seed=0)
        for _ in range(5):
            task.step(np.zeros(9))
        assert task.bus.failures == 0 and not task.safety.watchdog.tripped
    finally:
        stop.set()
        hogger.join()
        sys.setswitchinterval(interval)
        task.close()


@pytest.mark.slow
def test_clearing_a_stop_while_the_bus_is_still_dead_trips_the_watchdog_again():
    """`clear_stop` forgets the old failure window, not the fault: a bus that still does not answer opens a new
    window at its next transaction and the watchdog cuts torque again."""
    task = HardwareTask(hw_spec())
    emu = task.emulator
    try:
        task.reset(seed=0)
        emu.faults.dead = True
        with pytest.raises(SafetyStop, match="watchdog"):
            task.step(np.zeros(9))
        task.safety.clear_stop("robot checked, cable not yet reseated")
        with pytest.raises(SafetyStop, match="watchdog"):
            task.reset(seed=1)
        assert not any(emu.torque_enabled().values())
    finally:
        task.close()
