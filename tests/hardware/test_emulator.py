"""The emulator answers the unmodified ROBOTIS SDK like a bus of X-series servos."""

from __future__ import annotations

import numpy as np
import pytest
from dynamixel_sdk import (
    COMM_SUCCESS,
    GroupBulkRead,
    GroupSyncRead,
    GroupSyncWrite,
    PacketHandler,
    PortHandler,
)

from dexspec.hardware import protocol as P
from hardware.hardware_helpers import hw_spec


def _read1(ph, port, dxl_id, address):
    """One-byte read, retried: on a loaded host a reply can miss the SDK's timeout (that is not what we test)."""
    for _ in range(5):
        value, result, error = ph.read1ByteTxRx(port, dxl_id, address)
        if result == COMM_SUCCESS:
            return value, result, error
    raise AssertionError(f"servo {dxl_id} did not answer a read of address {address}")


def _open(emu):
    port = PortHandler(emu.port)
    assert port.openPort() and port.setBaudRate(1_000_000)
    return port, PacketHandler(2.0)


@pytest.mark.realtime
def test_ping_read_write_via_sdk(emulator):
    port, ph = _open(emulator)
    model, result, error = ph.ping(port, 10)
    assert (model, result, error) == (P.DEFAULT_MODEL_NUMBER, COMM_SUCCESS, 0)
    assert ph.ping(port, 99)[1] != COMM_SUCCESS  # no such servo: timeout
    assert ph.read2ByteTxRx(port, 50, P.XTable.MODEL_NUMBER.address)[0] == P.DEFAULT_MODEL_NUMBER
    assert ph.write1ByteTxRx(port, 11, P.XTable.TORQUE_ENABLE.address, 1) == (COMM_SUCCESS, 0)
    assert emulator.torque_enabled()[11] and not emulator.torque_enabled()[10]
    # EEPROM is locked while torque is on (Access error), as on a real servo
    assert ph.write1ByteTxRx(port, 11, P.XTable.OPERATING_MODE.address, 1)[1] == P.ERR_ACCESS
    port.closePort()


@pytest.mark.realtime
def test_sync_write_moves_servos_and_sync_read_sees_it(emulator):
    port, ph = _open(emulator)
    for i in emulator.ids:
        ph.write1ByteTxRx(port, i, P.XTable.TORQUE_ENABLE.address, 1)
    write = GroupSyncWrite(port, ph, P.XTable.GOAL_POSITION.address, 4)
    for k, i in enumerate(emulator.ids):
        write.addParam(i, list(P.to_bytes(2048 + 10 * (k + 1), 4)))
    assert write.txPacket() == COMM_SUCCESS
    import time

    time.sleep(0.3)  # first-order servos settle in ~5 time constants
    read = GroupSyncRead(port, ph, P.XTable.PRESENT_POSITION.address, 4)
    for i in emulator.ids:
        read.addParam(i)
    assert read.txRxPacket() == COMM_SUCCESS
    got = [read.getData(i, P.XTable.PRESENT_POSITION.address, 4) for i in emulator.ids]
    assert got == [2048 + 10 * (k + 1) for k in range(len(emulator.ids))]
    assert [g.ticks for g in emulator.goal_log] == got
    bulk = GroupBulkRead(port, ph)
    assert bulk.addParam(10, P.XTable.PRESENT_POSITION.address, 4)
    assert bulk.addParam(50, P.XTable.MODEL_NUMBER.address, 2)
    assert bulk.txRxPacket() == COMM_SUCCESS
    assert bulk.getData(10, P.XTable.PRESENT_POSITION.address, 4) == got[0]
    assert bulk.getData(50, P.XTable.MODEL_NUMBER.address, 2) == P.DEFAULT_MODEL_NUMBER
    port.closePort()


@pytest.mark.realtime
def test_out_of_range_goal_is_logged_and_rejected(emulator):
    port, ph = _open(emulator)
    result, error = ph.write4ByteTxRx(port, 10, P.XTable.GOAL_POSITION.address, 4000)  # past f0_base's 1.35 rad
    assert result == COMM_SUCCESS and error == P.ERR_DATA_LIMIT
    assert emulator.goal_log[-1].ticks == 4000 and not emulator.goal_log[-1].accepted
    port.closePort()


@pytest.mark.realtime
def test_overload_fault_sets_alert_and_cuts_torque(emulator):
    port, ph = _open(emulator)
    ph.write1ByteTxRx(port, 20, P.XTable.TORQUE_ENABLE.address, 1)
    emulator.faults.overload_ids.add(20)
    bits, result, error = _read1(ph, port, 20, P.XTable.HARDWARE_ERROR_STATUS.address)
    assert bits & P.HW_OVERLOAD and error & P.ERR_ALERT
    assert not emulator.torque_enabled()[20]
    # a servo in error refuses torque until it is rebooted
    assert ph.write1ByteTxRx(port, 20, P.XTable.TORQUE_ENABLE.address, 1)[1] & 0x7F == P.ERR_RESULT_FAIL
    emulator.faults.overload_ids.clear()
    assert ph.reboot(port, 20)[0] == COMM_SUCCESS
    import time

    time.sleep(0.01)
    assert _read1(ph, port, 20, P.XTable.HARDWARE_ERROR_STATUS.address)[0] == 0
    port.closePort()


@pytest.mark.realtime
def test_crc_fault_makes_sdk_report_corrupt(emulator):
    port, ph = _open(emulator)
    emulator.faults.crc_error_rate = 1.0
    assert ph.ping(port, 10)[1] != COMM_SUCCESS
    emulator.faults.crc_error_rate = 0.0
    assert ph.ping(port, 10)[1] == COMM_SUCCESS
    port.closePort()


@pytest.mark.slow
def test_lockstep_physics_advances_one_control_tick_per_state_read():
    from dexspec.hardware.driver.task import HardwareTask

    task = HardwareTask(hw_spec(port="emulator://first_order?lockstep=1&drop=0"))
    emu = task.emulator
    try:
        task.reset(seed=0)
        t0, reads0 = emu.sim_time, task.bus.transactions
        for _ in range(5):
            task.step(np.zeros(9))
        # each step: one state read (+ one error-status read that does not advance time); a read retried after a
        # lost reply is one more tick, so time moves in whole control periods, at least one per step
        ticks = (emu.sim_time - t0) / task.control_period
        assert ticks == pytest.approx(round(ticks)) and 5 <= round(ticks) <= task.bus.transactions - reads0
    finally:
        task.close()


def test_unknown_fault_or_plant_in_the_port_url_is_a_clear_error():
    from dexspec.hardware.ports import parse_emulator_url

    with pytest.raises(ValueError, match="unknown emulator fault 'dorp'.*drop"):
        parse_emulator_url("emulator://mujoco?dorp=0.1")
    with pytest.raises(ValueError, match="unknown emulator plant 'mujoko'"):
        parse_emulator_url("emulator://mujoko")
    assert parse_emulator_url("emulator")[0] == "auto"


@pytest.mark.realtime
def test_profile_velocity_caps_the_servo_speed_whatever_the_goal_jump(emulator):
    import time

    port, ph = _open(emulator)
    speed_units = 20  # 20 x 0.229 rpm = 0.48 rad/s
    assert ph.write4ByteTxRx(port, 11, P.XTable.PROFILE_VELOCITY.address, speed_units) == (COMM_SUCCESS, 0)
    ph.write1ByteTxRx(port, 11, P.XTable.TORQUE_ENABLE.address, 1)
    # a 0.46 rad jump, inside the base joint's +-0.48 rad (a goal outside the EEPROM limits is refused)
    assert ph.write4ByteTxRx(port, 11, P.XTable.GOAL_POSITION.address, 2048 + 300) == (COMM_SUCCESS, 0)
    t0 = time.monotonic()
    time.sleep(0.2)
    ticks, result, _ = ph.read4ByteTxRx(port, 11, P.XTable.PRESENT_POSITION.address)
    moved = (ticks - 2048) * P.RAD_PER_TICK
    elapsed = time.monotonic() - t0
    assert result == COMM_SUCCESS
    # + 0.1 s: physics time between the goal's packet and t0 (the write's reply round trip, longer on a busy host);
    # an uncapped servo would have moved the whole 0.46 rad
    assert 0.02 < moved <= speed_units * P.RAD_S_PER_VELOCITY_UNIT * (elapsed + 0.1)
    port.closePort()
