"""`dexspec validate --hardware`: check the robot before a run, without enabling torque, and estimate robot time.

The preflight reads only: the port opens at the spec's baud, every finger id answers ping with the expected model
number, every joint reads inside its limits, no servo reports a hardware error, the object servo answers. Each
problem is one line that names the servo, the joint and what was expected, so it can be fixed without a debugger.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from dexspec.hardware import protocol as P
from dexspec.hardware.calibration import calibration_of
from dexspec.hardware.driver.bus import BusError, DynamixelBus
from dexspec.hardware.driver.connect import EMULATOR_LATENCY_MS, check_supported, start_port, start_pose
from dexspec.hardware.driver.identify import identify, retry
from dexspec.hardware.driver.reset import CLEAR_POSE
from dexspec.hardware.driver.safety import Limits, limits_of
from dexspec.hardware.ports import check_port
from dexspec.hardware.section import hardware_section
from dexspec.schema.catalog import DCLAW_SERVO
from dexspec.schema.robot_description import describe, joint_names

if TYPE_CHECKING:
    from dexspec.schema import Spec

RANGE_SLACK = 0.05  # rad: a joint resting this close outside its commanded range still passes (encoder noise)
RESET_SETTLE_S = 0.5
OBJECT_RESET_SPEED = 1.5  # rad/s the object servo turns the object back at


def estimate_reset_s(spec: Spec) -> float:
    """Seconds of one scripted reset: lift, object back over the goal distance, return, settle."""
    start = start_pose(spec)
    clear = np.tile(CLEAR_POSE, len(start) // 3)
    travel = float(np.max(np.abs(clear - start)))
    v = spec.hardware.safety.max_velocity if spec.hardware else (describe(spec).servo or DCLAW_SERVO).max_velocity
    obj = abs(spec.goal.angle - 0.5 * (spec.object.initial_angle.low + spec.object.initial_angle.high))
    return 2 * travel / v + obj / OBJECT_RESET_SPEED + 2 * RESET_SETTLE_S


def robot_time_phases(spec: Spec) -> dict[str, tuple[int, float]]:
    """The phases of a run that move the robot: name -> (episodes, robot seconds), in the order they run.

    An episode costs ``horizon / control_rate`` plus one scripted reset (`estimate_reset_s`). Before training: the
    chance level (random and initial policy, ``evaluation.confirm_rollouts`` each), opt-in on hardware
    (``evaluation.chance``), or without it the random-return baseline of min(trajectories_per_iter, 50) episodes.
    Then training, the evaluations every ``evaluation.every`` iterations, and one confirmation; every further full
    pass of the evaluation that does not confirm costs another ``confirm_rollouts``."""
    alg, ev = spec.algorithm, spec.evaluation
    per_episode = alg.horizon / spec.robot.control_rate + estimate_reset_s(spec)
    counts = {
        "chance level" if spec.chance_level else "random baseline": (
            2 * ev.confirm_rollouts if spec.chance_level else min(alg.trajectories_per_iter, 50)
        ),
        "training": alg.iterations * alg.trajectories_per_iter,
        "evaluation": (alg.iterations // ev.every) * ev.rollouts,
        "confirmation": ev.confirm_rollouts,
    }
    return {name: (n, n * per_episode) for name, n in counts.items()}


def estimate_robot_time_s(spec: Spec) -> float:
    """Robot seconds of a run: the sum of `robot_time_phases`."""
    return sum(seconds for _, seconds in robot_time_phases(spec).values())


def describe_robot_time(spec: Spec) -> str:
    """One line for `dexspec validate --hardware`: the total robot minutes and what they are spent on."""
    phases = robot_time_phases(spec)
    parts = [f"{name} {n} episodes {seconds / 60:.1f} min" for name, (n, seconds) in phases.items()]
    total = sum(seconds for _, seconds in phases.values()) / 60
    chance = spec.evaluation.chance
    note = "" if spec.chance_level else f"; chance level off (evaluation.chance: {str(chance).lower()})"
    hours = f" = {total / 60:.1f} h" if total >= 120 else ""
    return f"robot time for the whole run: {total:.1f} min{hours} ({', '.join(parts)}{note})"


def run_preflight(spec: Spec, port: str | None = None) -> list[str]:
    """Problems found (empty = ready). ``port`` overrides ``spec.hardware.port`` (tests pass an emulator's pty)."""
    try:
        check_supported(spec)
        check_port(spec)  # the same parser, and the same message, as `dexspec run`
        calibration_of(spec)
        limits_of(spec)
    except (BusError, ValueError) as exc:
        return [str(exc)]
    emulator = None
    latency = None
    try:
        if port is None:
            port, latency, emulator = start_port(spec)
        bus = DynamixelBus(spec, port, latency if latency is not None else EMULATOR_LATENCY_MS if emulator else None)
        try:
            bus.open()
        except BusError as exc:
            return [f"{exc} (hardware.port)"]
        try:
            return _check(spec, bus, limits_of(spec))
        finally:
            bus.close()
    finally:
        if emulator is not None:
            emulator.stop()


def _check(spec: Spec, bus: DynamixelBus, limits: Limits) -> list[str]:
    hw = hardware_section(spec)
    joints = joint_names(spec)
    problems, answered = identify(spec, bus, tries=3)
    for k, dxl_id in enumerate(hw.motor_ids):
        if dxl_id not in answered:
            continue
        what = f"servo id {dxl_id} (joint {joints[k]})"
        ticks = retry(lambda i=dxl_id: bus.read(i, P.XTable.PRESENT_POSITION))
        if ticks is None:
            problems.append(f"{what} does not answer a read of Present Position")
        else:
            q = bus.calib.to_radians(k, ticks)
            lo, hi = limits.low[k], limits.high[k]
            if not lo - RANGE_SLACK <= q <= hi + RANGE_SLACK:
                problems.append(
                    f"{what} reads {q:.3f} rad, outside its limits [{lo:.3f}, {hi:.3f}] rad; move it "
                    "into range by hand (torque is off) or check hardware.calibration"
                )
        bits = retry(lambda i=dxl_id: bus.read(i, P.XTable.HARDWARE_ERROR_STATUS))
        if bits:
            problems.append(f"{what} reports a hardware error: {P.describe_hardware_error(bits)} (reboot it)")
    obj = hw.object_motor_id
    if obj in answered and retry(lambda: bus.read(obj, P.XTable.PRESENT_POSITION)) is None:
        problems.append(f"object servo id {obj} does not answer a read of Present Position")
    return problems
