"""Safety below the policy: limits hold for any policy output and under every injected bus fault."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dexspec.hardware.driver.safety import SafetyStop, clamp_command, limits_of
from hardware.hardware_helpers import LOCKSTEP, hw_spec

SPEC = hw_spec("+robot.joint_limits.f0_mid=[-1.0,0.5]")
LIMITS = limits_of(SPEC)
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@pytest.mark.slow
def test_spec_can_only_narrow_the_physical_range():
    from dexspec.schema.models import AngleRange

    wide = hw_spec()  # validation already refuses a wider range; the safety layer must hold even if bypassed
    wide.robot.joint_limits["f1_base"] = AngleRange.model_construct(low=-3.0, high=3.0)
    with pytest.raises(ValueError, match=r"f1_base: \[-3, 3\] rad .* outside the physical range .* \[-0.48, 0.48\]"):
        limits_of(wide)  # the one merge rule (schema/robot_description.py): refused, as in sim and validation
    assert (LIMITS.low[1], LIMITS.high[1]) == (-1.0, 0.5)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(arrays(float, (20, 9), elements=floats))
def test_no_command_exceeds_position_or_velocity_limits(targets):
    prev = LIMITS.mid.copy()
    for target in targets:
        cmd = clamp_command(target, prev, LIMITS)
        assert np.all(np.isfinite(cmd))
        assert np.all(cmd >= LIMITS.low) and np.all(cmd <= LIMITS.high)
        assert np.all(np.abs(cmd - prev) <= LIMITS.max_step + 1e-12)
        prev = cmd


def _task(port: str, *overrides: str):
    from dexspec.hardware.driver.task import HardwareTask

    return HardwareTask(hw_spec(*overrides, port=port))  # 10 Hz: the paper's rate, a 100 ms watchdog


def _assert_log_within_limits(emu, limits, period: float) -> None:
    """Every goal the servos received is inside the range and no faster than the velocity limit.

    Speed is judged per control step elapsed between two received goals: a dropped sync write means the next goal
    legitimately lies two steps away (the servo moved at the limit speed for two periods).
    """
    per_id: dict[int, list[tuple[float, float]]] = {}
    for g in emu.goal_log:
        if g.id != emu.object_id:
            per_id.setdefault(g.id, []).append((g.time, g.radians))
    assert per_id, "no goal reached the servos"
    for dxl_id, rows in per_id.items():
        k = emu.ids.index(dxl_id)
        t, g = np.array(rows).T
        assert np.all(g >= limits.low[k] - 1e-3) and np.all(g <= limits.high[k] + 1e-3), dxl_id
        steps = np.maximum(1, np.ceil(np.diff(t) / period - 0.25))
        assert np.all(np.abs(np.diff(g)) <= steps * limits.max_step + 2e-3), dxl_id  # + one tick of rounding


@pytest.mark.parametrize(
    "faults",
    ["drop=0.15", "crc=0.02", "late=0.2:0.004", "late=0.1:0.02", "reboot=21", ""],
)
@pytest.mark.slow
def test_faults_never_let_a_command_outside_limits_through(faults):
    reboot = faults.startswith("reboot")
    task = _task(f"emulator://first_order?lockstep=1&{'' if reboot else faults}")  # replies never wait on the host
    rng = np.random.default_rng(0)
    try:
        try:
            task.reset(seed=0)
            if reboot:  # servo 21 power-cycles during the episode, at its next packet
                task.emulator.faults.reboot_after_goals = 0
                task.emulator.faults.reboot_ids = {21}
            for _ in range(15):
                task.step(rng.uniform(-3, 3, size=9))  # out-of-range actions too: the task clips, safety clamps
        except SafetyStop as stop:  # a bad enough bus may be stopped: that must be a clear report, torque off
            assert "torque is off" in str(stop) or "refused torque" in str(stop)
            assert faults and "reboot" not in faults
        if "reboot" in faults:
            assert task.reboots == [21]  # the rebooted servo was re-armed, the episode went on
            assert task.emulator.torque_enabled()[21]
    finally:
        emu = task.emulator
        task.close()
    _assert_log_within_limits(emu, task.safety.limits, task.control_period)


@pytest.mark.slow
@pytest.mark.parametrize("fault,needle", [("overload", "overload"), ("overheat", "overheating")])
def test_hardware_error_is_a_safe_stop(fault, needle):
    task = _task(LOCKSTEP)
    try:
        task.reset(seed=0)
        task.step(np.zeros(9))
        setattr(task.emulator.faults, f"{fault}_ids", {31})
        with pytest.raises(SafetyStop, match=f"servo 31.*{needle}"):
            task.step(np.zeros(9))
        assert not any(task.emulator.torque_enabled().values())  # the in-process link delivered the broadcast
    finally:
        task.close()


@pytest.mark.slow
@pytest.mark.realtime
def test_watchdog_cuts_torque_within_one_control_period():
    from dexspec.hardware.driver.task import HardwareTask

    # The watchdog is a wall-clock thread, so this is a real-time test. 4 Hz with the default 200 ms watchdog_timeout:
    # it fires after 140 ms and must have cut torque within 200 ms, 60 ms of scheduling slack on a loaded host; the
    # lockstep link keeps the emulator's own replies out of the measurement.
    task = HardwareTask(hw_spec("robot.control_rate=4Hz"))
    emu = task.emulator
    try:
        task.reset(seed=0)
        task.step(np.zeros(9))
        assert all(emu.torque_enabled()[i] for i in emu.ids)
        emu.faults.dead = True  # replies stop reaching the host; the servos still hear it
        t0 = time.monotonic()
        with pytest.raises(SafetyStop, match="watchdog"):
            task.step(np.zeros(9))
        # every servo received torque-off no later than min(watchdog_timeout, control period) after the first
        # unanswered request
        offs = {i: t for t, i, on in emu.torque_log if not on and t >= t0}
        assert set(offs) >= set(emu.ids)
        assert max(offs.values()) - task.bus.failing_since <= task.safety.limits.watchdog_s
        assert not any(emu.torque_enabled().values())
    finally:
        task.close()


class _FakeBus:
    """Just enough of DynamixelBus for the safety layer: records goals and emergency stops."""

    ids = [10, 11, 12, 20, 21, 22, 30, 31, 32]
    failing_since = None

    def __init__(self):
        self.goals: list[np.ndarray] = []
        self.stopped = 0

    def write_goals(self, q):
        self.goals.append(np.array(q))

    def torque_off_all(self):
        self.stopped += 1


def _reading(q, current_ma):
    from dexspec.hardware.driver.bus import Reading

    n = len(q)
    return Reading(0.0, np.array(q, float), np.zeros(n), np.full(n, float(current_ma)), np.full(n, 35.0), 0.0, [])


def test_over_current_backs_off_then_stops_when_sustained():
    from dexspec.hardware.driver.safety import BACKOFF_RAD, SafetyLayer

    spec = hw_spec()  # 10 Hz: one second of over-current = 10 readings
    bus = _FakeBus()
    safety = SafetyLayer(spec, bus)
    safety.sync_to(np.zeros(9))
    blocked = np.zeros(9)  # the finger is stuck against the valve at 0 rad
    safety.check(_reading(blocked, 500.0))
    safety.command(np.full(9, 1.0))
    assert np.allclose(bus.goals[-1], spec.hardware.safety.max_velocity / 10)  # normal: rate-limited towards it
    safety.check(_reading(blocked, 2000.0))  # pushing at stall current
    safety.command(np.full(9, 1.0))
    assert np.all(bus.goals[-1] <= BACKOFF_RAD + 1e-12)  # backed off to just past where it is stuck
    for _ in range(8):
        safety.check(_reading(blocked, 2000.0))
    assert bus.stopped == 0
    with pytest.raises(SafetyStop, match="servo 10: 2000 mA > max_current_ma 1200"):
        safety.check(_reading(blocked, 2000.0))
    assert bus.stopped == 1


def test_temperature_over_threshold_stops_at_once():
    from dexspec.hardware.driver.safety import SafetyLayer

    bus = _FakeBus()
    safety = SafetyLayer(hw_spec("+hardware.safety.max_temperature_c=60"), bus)
    r = _reading(np.zeros(9), 100.0)
    r.temperatures_c[4] = 61.0
    with pytest.raises(SafetyStop, match="servo 21: 61 C > max_temperature_c 60"):
        safety.check(r)
    assert bus.stopped == 1


@pytest.mark.slow
def test_a_reading_outside_the_physical_range_is_a_safe_stop():
    task = _task(LOCKSTEP)
    try:
        task.reset(seed=0)
        task.step(np.zeros(9))
        task.emulator.faults.position_bias = {22: 3.0}  # the horn of servo 22 slipped by 3 rad
        with pytest.raises(SafetyStop, match="servo 22: reads .* outside the joint's physical range"):
            task.step(np.zeros(9))
    finally:
        task.close()


def test_measured_goal_anchor_keeps_commands_one_step_from_the_joints():
    """robot.goal_anchor: measured on hardware as in simulation: a finger held back never gets a goal more than one
    control step of motion away from where it is (ROBEL's rule); without it the goal walks on at the rate limit."""
    from dexspec.hardware.driver.safety import SafetyLayer

    window = hw_spec().hardware.safety.max_velocity / 10  # rad per control step at 10 Hz
    for anchor, expected in (("previous", 3 * window), ("measured", window)):
        bus = _FakeBus()
        safety = SafetyLayer(hw_spec(f"+robot.goal_anchor={anchor}"), bus)
        safety.sync_to(np.zeros(9))
        for _ in range(3):  # the finger is stuck at 0 rad, below the current limit
            safety.check(_reading(np.zeros(9), 500.0))
            safety.command(np.full(9, 1.0))
        assert np.allclose(bus.goals[-1], np.minimum(expected, safety.limits.high))  # the base joints: +-0.48
