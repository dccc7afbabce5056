"""The scripted reset between episodes: lift the fingers clear, reset the object with its servo, check, retry.

Every motion goes through the safety layer at the control rate (rate-limited, clamped), so a reset can never move
faster than a policy could. After ``hardware.safety.reset_retries`` failed attempts the robot is left torque-off and
`ResetFailed` asks a person to put it right, naming the servos that are off.

A reset never re-arms a safety stop: a retry is for a pose that was not reached, not for a stop. If the watchdog
tripped or a limit stopped the robot (even during an earlier attempt), the reset raises `SafetyStop` before it
enables any torque, and `ResetFailed` latches a stop of its own (see `safety` for how a person clears one).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from dexspec.hardware.driver.bus import DynamixelBus, Reading
from dexspec.hardware.driver.safety import SafetyLayer, SafetyStop
from dexspec.hardware.section import hardware_section, object_scale

if TYPE_CHECKING:
    from dexspec.schema import Spec

# Fingers raised away from the object: base centred, mid joint folded back, tip straight (D'Claw joint order).
CLEAR_POSE = (0.0, -1.0, 0.0)  # tips 5 cm over the spokes, inside ROBEL's middle-joint range (+-pi/3)
OBJECT_TOLERANCE = 0.05  # rad: how close the object servo must bring the object
OBJECT_TIMEOUT = 4.0  # s
CONTACT_SLACK = 0.5  # rad: how far from its start angle a finger held off by the object may rest
CONTACT_CURRENT_MA = 150.0  # what "held off" means: the servo is visibly pushing


class ResetFailed(SafetyStop):
    """The reset did not reach its pose after every retry; the robot is torque-off and needs a person."""


def read_until_ok(bus: DynamixelBus, safety: SafetyLayer, max_tries: int = 1000) -> Reading:
    """Retry the sync read until every servo answers; the watchdog cuts torque if that takes too long."""
    for _ in range(max_tries):
        reading = bus.read_state()
        if reading.ok:
            return reading
        if safety.stop_reason is not None:
            raise SafetyStop(f"servos {reading.missing} do not answer; {safety.stop_reason}")
        bus.drain()
    raise SafetyStop(f"servos {reading.missing} do not answer")


def errors_until_ok(bus: DynamixelBus, safety: SafetyLayer, max_tries: int = 1000) -> dict[int, int]:
    """Hardware Error Status of every servo, retried like `read_until_ok` (a failure must not be left dangling:
    the watchdog would take the idle time that follows for a dead bus)."""
    for _ in range(max_tries):
        errors = bus.read_hardware_errors()
        if len(errors) == len(bus.all_ids):
            return errors
        if safety.stop_reason is not None:
            raise SafetyStop(f"servos do not answer a read of Hardware Error Status; {safety.stop_reason}")
        bus.drain()
    raise SafetyStop("servos do not answer a read of Hardware Error Status")


class Resetter:
    def __init__(
        self, spec: Spec, bus: DynamixelBus, safety: SafetyLayer, start_pose: np.ndarray, wait: Callable[[], object]
    ):
        self.spec = spec
        self.bus = bus
        self.safety = safety
        self.start_pose = np.clip(start_pose, safety.limits.low, safety.limits.high)
        n_fingers = len(start_pose) // 3
        self.clear_pose = np.clip(np.tile(CLEAR_POSE, n_fingers), safety.limits.low, safety.limits.high)
        self.hw_safety = hardware_section(spec).safety  # the spec's hardware.safety
        self.tolerance = float(self.hw_safety.reset_tolerance)
        # in the object joint's unit: a slide read through its servo's pinion (object.sensors) scales both
        self.object_tolerance = OBJECT_TOLERANCE * object_scale(spec)
        self.object_accepted = max(OBJECT_TOLERANCE, self.tolerance) * object_scale(spec)
        self.retries = int(self.hw_safety.reset_retries)
        self.wait = wait  # sleeps until the next control tick
        self.attempts_log: list[str] = []

    def move_to(self, pose: np.ndarray, settle_steps: int = 3) -> Reading:
        """Walk the goals to ``pose`` at the safety layer's rate; returns the reading once settled (or timed out)."""
        reading = read_until_ok(self.bus, self.safety)
        last = self.safety.last_command
        if last is None:
            last = self.safety.sync_to(reading.positions)
        max_steps = int(np.max(np.abs(pose - last)) / self.safety.limits.max_step) + 1
        for _ in range(max_steps + settle_steps + 20):
            self.safety.command(pose)
            self.wait()
            reading = read_until_ok(self.bus, self.safety)
            self.safety.check(reading, errors_until_ok(self.bus, self.safety))
            arrived = np.allclose(self.safety.reference(), pose)
            if arrived and np.max(np.abs(reading.positions - pose)) < self.tolerance:
                settle_steps -= 1
                if settle_steps <= 0:
                    break
        return reading

    def reset_object(self, target: float) -> float:
        """Engage the object servo, drive the object to ``target``, disengage; returns the angle reached."""
        bus = self.bus
        bus.write_object_goal(self._read_object())  # hold where it is before torque-on (no jump)
        if bus.set_torque([bus.object_id], True):
            raise SafetyStop(f"object servo {bus.object_id} refused torque (hardware error or not answering)")
        bus.write_object_goal(target)
        deadline = time.monotonic() + OBJECT_TIMEOUT
        angle = self._read_object()
        while abs(angle - target) > self.object_tolerance and time.monotonic() < deadline:
            self.wait()
            angle = self._read_object()
        bus.set_torque([bus.object_id], False)  # disengaged: the valve spins freely during the episode
        return angle

    def _read_object(self) -> float:
        reading = read_until_ok(self.bus, self.safety)
        return reading.object_angle

    def __call__(self, object_target: float) -> tuple[Reading, int]:
        """Run the reset; returns the final reading and the number of attempts it took."""
        failures: list[str] = []
        for attempt in range(1, self.retries + 2):
            self.safety.ensure_armed()  # a stop latched during an earlier attempt ends the reset here
            errors = errors_until_ok(self.bus, self.safety)
            bad = {i: b for i, b in errors.items() if b}
            if bad:
                self.safety.emergency_stop(
                    f"reset: servos with hardware errors {sorted(bad)}; reboot them or inspect the robot"
                )
            # torque-on makes a servo jump to its Goal Position register: set it to where the finger is first
            reading = read_until_ok(self.bus, self.safety)
            self.bus.rearm_bus_watchdog()  # an expiry while the policy was updated would refuse every goal below
            self.bus.write_goals(self.safety.sync_to(reading.positions))
            refused = self.bus.set_profile_velocity(self.hw_safety.max_velocity)
            refused += self.bus.set_torque(self.bus.ids, True)
            if refused:
                failures.append(f"attempt {attempt}: servos {refused} refused torque")
                continue
            clear = self.move_to(self.clear_pose)
            # every servo must reach the contact-free pose: this is where a weak or slipping servo shows
            off = [self.bus.ids[i] for i in np.nonzero(np.abs(clear.positions - self.clear_pose) > self.tolerance)[0]]
            angle = self.reset_object(object_target)
            reading = self.move_to(self.start_pose)
            err = np.abs(reading.positions - self.start_pose)
            # at the start pose a finger may rest on the object (box): pushing on it counts as arrived
            blocked = (err <= CONTACT_SLACK) & (reading.currents_ma >= CONTACT_CURRENT_MA)
            off += [self.bus.ids[i] for i in np.nonzero((err > self.tolerance) & ~blocked)[0]]
            if not off and abs(reading.object_angle - object_target) <= self.object_accepted:
                self.attempts_log.append(f"reset ok after {attempt} attempt(s)")
                return reading, attempt
            failures.append(
                f"attempt {attempt}: servos {off} off by more than {self.tolerance:.3f} rad, "
                f"object at {angle:.3f} rad (target {object_target:.3f})"
            )
        message = (
            "scripted reset failed after "
            f"{self.retries + 1} attempts ({'; '.join(failures)}); torque is off. Please put the fingers and the "
            "object back by hand, check the servos, then start the run again."
        )
        self.safety.trip(message)
        raise ResetFailed(message)
