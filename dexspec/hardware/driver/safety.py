"""Safety below the policy: every goal position that reaches a servo passes `SafetyLayer.command` first.

The limits are not the spec's to loosen: joint ranges are the robot description's commanded ranges (the physical
range narrowed by ``spec.robot.joint_limits``, by the one rule of ``schema.robot_description``), the per-step
change of a goal is capped by ``hardware.safety.max_velocity x control period``, and current, temperature and
Hardware Error Status are checked on every reading. A watchdog thread cuts torque (broadcast, no reply needed)
when the bus has not answered for ``min(watchdog_timeout, control period)``, so a dead bus never leaves the fingers
pushing for longer than one control step. Anything that trips raises `SafetyStop` in the control loop, after
torque is already off.

A stop is latched. Once the watchdog has fired, or `SafetyLayer.trip`/`emergency_stop` has run (limits, errors, a
failed reset), every torque-on the bus is asked for raises `SafetyStop` (`DynamixelBus.torque_guard`), and so does
every command. Nothing clears it by itself: a scripted reset does not, a retry does not, and neither does a fault
that has gone away. A person clears it in one of two ways, after looking at the robot:

- start the run again (``dexspec run --resume RUN_DIR``, or a new ``dexspec run``). A new process has a new safety
  layer, so the latch lives exactly as long as the task that tripped;
- in code, ``task.safety.clear_stop("what was checked")``. It is recorded in ``events`` and in the log. dexspec
  itself never calls it.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from dexspec.core.task import TaskError
from dexspec.hardware import protocol as P
from dexspec.hardware.driver.bus import BusError, DynamixelBus, Reading
from dexspec.hardware.driver.identify import verify_servos
from dexspec.hardware.section import hardware_section
from dexspec.schema.robot_description import describe

if TYPE_CHECKING:
    from dexspec.schema import Spec

log = logging.getLogger("dexspec.hardware")

OVER_CURRENT_S = 1.0  # seconds of over-current (despite backing off) before a safe stop
BACKOFF_RAD = 0.05  # how far past its measured angle an over-current joint may still be commanded
READING_SLACK = 0.3  # rad beyond the physical range a reading may lie (compliance, encoder noise) before a stop


class SafetyStop(TaskError):
    """The robot was stopped (torque off) for a safety reason; the message says which servo and why."""


@dataclass(frozen=True)
class Limits:
    low: np.ndarray  # (n,) rad
    high: np.ndarray  # (n,) rad
    max_step: float  # rad per control step
    max_current_ma: float
    max_temperature_c: float
    watchdog_s: float
    physical_low: np.ndarray  # (n,) the robot's range (catalogue), before the spec narrowed it
    physical_high: np.ndarray
    anchor_to_measured: bool = False  # robot.goal_anchor: measured (ROBEL's rule)

    @property
    def mid(self) -> np.ndarray:
        return 0.5 * (self.low + self.high)


def limits_of(spec: Spec) -> Limits:
    """The robot description's commanded ranges (``schema.robot_description``: the merge rule the simulation and
    `dexspec validate` apply too; a limit it refuses raises its one-line ValueError); hardware.safety for the rest."""
    robot = describe(spec)
    commanded = np.array(robot.commanded(spec.robot.joint_limits), dtype=float).reshape(-1, 2)
    low, high = commanded[:, 0].copy(), commanded[:, 1].copy()
    physical = (np.array([j.low for j in robot.joints]), np.array([j.high for j in robot.joints]))
    s = hardware_section(spec).safety
    period = 1.0 / spec.robot.control_rate
    return Limits(
        low=low,
        high=high,
        max_step=float(s.max_velocity * period),
        max_current_ma=float(s.max_current_ma),
        max_temperature_c=float(s.max_temperature_c),
        watchdog_s=float(min(s.watchdog_timeout, period)),
        physical_low=physical[0],
        physical_high=physical[1],
        anchor_to_measured=spec.robot.anchors_goals_to_measured,
    )


def clamp_command(target: np.ndarray, previous: np.ndarray, limits: Limits) -> np.ndarray:
    """Rate-limit around the previous command, then clip to the joint range.

    ``previous`` is itself always inside the range (it was clamped), so the result satisfies both limits at once.
    NaN targets (a broken policy output) hold the previous command.
    """
    target = np.where(np.isfinite(target), target, previous)
    step = np.clip(target, previous - limits.max_step, previous + limits.max_step)
    return np.clip(step, limits.low, limits.high)


class Watchdog:
    """Background thread: torque off when the bus has been failing for longer than ``timeout``; latches."""

    def __init__(self, bus: DynamixelBus, timeout: float, poll: float = 0.002, margin: float = 0.3):
        self.bus = bus
        self.limit_s = timeout
        # fire early enough that the broadcast has reached the servos by ``timeout``: poll period, the write, and
        # the scheduling delay of a busy host all come out of the margin (a fraction of the timeout, >= 10 ms)
        self.timeout = max(timeout - max(margin * timeout, 0.01), 0.5 * timeout)
        self.poll = poll
        self.tripped_at: float | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="dxl-watchdog", daemon=True)

    def start(self) -> Watchdog:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=1.0)

    @property
    def tripped(self) -> bool:
        return self.tripped_at is not None

    @property
    def reason(self) -> str:
        return f"watchdog: the bus stopped answering for more than {self.limit_s:.3f} s; torque is off"

    def clear(self) -> None:
        """Only for `SafetyLayer.clear_stop` (a person's explicit action); see the module docstring."""
        self.tripped_at = None

    def _run(self) -> None:
        while not self._stop.wait(self.poll):
            since = self.bus.failing_since
            if since is not None and self.tripped_at is None and time.monotonic() - since > self.timeout:
                with self.bus.arm_lock:  # no torque-on packet can go out between the latch and the broadcast
                    self.tripped_at = time.monotonic()
                    self.bus.torque_off_all()


class SafetyLayer:
    """Owns the last command; every goal goes through `command`, every reading through `check`."""

    def __init__(self, spec: Spec, bus: DynamixelBus, over_current_s: float = OVER_CURRENT_S):
        self.spec = spec
        self.bus = bus
        self.limits = limits_of(spec)
        self.last_command: np.ndarray | None = None
        # a finger pushing against the object draws stall current for a moment; only a sustained over-current,
        # after the goal has been backed off towards the measured angle, is a fault
        self.over_current_steps = max(3, int(round(over_current_s * spec.robot.control_rate)))
        self._over = np.zeros(len(self.limits.low), dtype=int)
        self._measured: np.ndarray | None = None
        self.watchdog = Watchdog(bus, self.limits.watchdog_s)
        self.events: list[str] = []
        self._stopped: str | None = None  # the latched reason of the first stop; see the module docstring
        bus.torque_guard = self.ensure_armed

    def start(self) -> None:
        """Check that the servos on the bus are the spec's (ids answer, model numbers match), then arm the watchdog.

        Nothing has enabled torque yet: a servo of another model has another control table, so every address this
        code writes could mean something else on it, and a run must not start on it (the preflight's check).
        """
        problems = verify_servos(self.spec, self.bus)
        if problems:
            raise BusError("; ".join(problems))
        refused = self.bus.arm_bus_watchdog()
        if refused:
            ms = self.bus.bus_watchdog_units * P.BUS_WATCHDOG_UNIT_S * 1000
            raise BusError(
                f"servos {refused} refused Bus Watchdog (98) = {self.bus.bus_watchdog_units} ({ms:.0f} ms): it needs "
                "firmware v38 or later (update it with DYNAMIXEL Wizard); a run does not start without it"
            )
        self.watchdog.start()

    @property
    def stop_reason(self) -> str | None:
        """Why torque is latched off (None while armed)."""
        if self._stopped is None and self.watchdog.tripped:
            return self.watchdog.reason
        return self._stopped

    def ensure_armed(self) -> None:
        """Raise `SafetyStop` while a stop is latched (the bus calls this around every torque-on)."""
        reason = self.stop_reason
        if reason is not None:
            raise SafetyStop(
                f"{reason}. Torque stays off until a person has checked the robot and starts the run again "
                "(or calls SafetyLayer.clear_stop)"
            )

    def clear_stop(self, note: str) -> None:
        """A person's explicit release of a latched stop (``note``: what they checked). Never called by dexspec."""
        if self.stop_reason is not None:
            self.events.append(f"stop cleared ({note}); it was: {self.stop_reason}")
            log.warning("safety stop cleared by hand (%s); it was: %s", note, self.stop_reason)
        self._stopped = None
        # the bus's failure window belongs to the stop just cleared: the next failed transaction opens a new one
        # (otherwise the watchdog re-trips at once on the old window, before the first read after the release)
        self.bus.failing_since = None
        self.watchdog.clear()
        self._over[:] = 0

    def stop(self) -> None:
        self.watchdog.stop()

    def sync_to(self, positions: np.ndarray) -> np.ndarray:
        """Take the measured pose as the rate limiter's reference (after a reset or torque-on); returns it."""
        self.last_command = np.clip(np.nan_to_num(positions, nan=0.0), self.limits.low, self.limits.high)
        return self.last_command

    def reference(self) -> np.ndarray:
        """The last command, the rate limiter's reference (`SafetyStop` while the robot has not been read)."""
        if self.last_command is None:
            raise SafetyStop("no reference pose: read the robot before commanding it")
        return self.last_command

    def command(self, target: np.ndarray) -> np.ndarray:
        """Clamp ``target`` (rad) and send it; returns what was sent."""
        self.ensure_armed()
        last = self.reference()
        target = np.asarray(target, dtype=float)
        if self.limits.anchor_to_measured and self._measured is not None:
            # ROBEL's D'Claw: a goal at most one control step of motion from where the joint is (the simulation's
            # ``robot.goal_anchor: measured``); the rate limit below still holds around the last command
            reach = self.limits.max_step
            target = np.clip(target, self._measured - reach, self._measured + reach)
        cmd = clamp_command(target, last, self.limits)
        if self._measured is not None and self._over.any():
            # current limiting: an over-current joint may not be asked to push further than BACKOFF rad
            near = np.clip(cmd, self._measured - BACKOFF_RAD, self._measured + BACKOFF_RAD)
            near = np.clip(near, last - self.limits.max_step, last + self.limits.max_step)
            cmd = np.clip(np.where(self._over > 0, near, cmd), self.limits.low, self.limits.high)
        self.bus.write_goals(cmd)
        self.last_command = cmd
        return cmd

    def check(self, reading: Reading, hw_errors: dict[int, int] | None = None) -> None:
        """Raise `SafetyStop` (after torque off) on over-current, over-temperature or hardware error bits."""
        problems = []
        for dxl_id, bits in (hw_errors or {}).items():
            if bits:
                problems.append(f"servo {dxl_id}: hardware error ({P.describe_hardware_error(bits)})")
        if reading.ok:
            self._measured = reading.positions.copy()
            # an angle the joint cannot physically have means a slipped horn, a bad encoder or a wrong calibration:
            # the model of the robot is wrong, so nothing commanded from it can be trusted
            outside = (reading.positions < self.limits.physical_low - READING_SLACK) | (
                reading.positions > self.limits.physical_high + READING_SLACK
            )
            problems += [
                f"servo {self.bus.ids[i]}: reads {reading.positions[i]:.3f} rad, outside the joint's physical range "
                f"[{self.limits.physical_low[i]:.3f}, {self.limits.physical_high[i]:.3f}] (check calibration/horn)"
                for i in np.nonzero(outside)[0]
            ]
            hot = np.nonzero(reading.temperatures_c > self.limits.max_temperature_c)[0]
            problems += [
                f"servo {self.bus.ids[i]}: {reading.temperatures_c[i]:.0f} C > max_temperature_c "
                f"{self.limits.max_temperature_c:.0f}"
                for i in hot
            ]
            over = reading.currents_ma > self.limits.max_current_ma
            self._over = np.where(over, self._over + 1, 0)
            problems += [
                f"servo {self.bus.ids[i]}: {reading.currents_ma[i]:.0f} mA > max_current_ma "
                f"{self.limits.max_current_ma:.0f} for {self._over[i]} readings"
                for i in np.nonzero(self._over >= self.over_current_steps)[0]
            ]
        if problems:
            self.emergency_stop("; ".join(problems))

    def trip(self, reason: str) -> None:
        """Latch a stop and cut torque (broadcast, then confirmed by a read where the servos answer)."""
        if self._stopped is None:
            self._stopped = reason
        self.events.append(reason)
        self.bus.torque_off_all()
        confirm = getattr(self.bus, "confirm_torque_off", None)
        if confirm is not None:
            confirm()

    def emergency_stop(self, reason: str) -> None:
        self.trip(reason)
        raise SafetyStop(reason)
