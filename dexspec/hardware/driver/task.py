"""The D'Claw on its Dynamixel bus as a `dexspec.core.task.VectorTask` (num_envs = 1), for the simulation's runtime.

Observation, reward, success, action mapping and noise come from the spec's `TaskCore` (`dexspec.core.task_core`),
the one the simulation holds, fed with bus readings, so a policy cannot tell the backends apart. A control step is:
map the action to goals -> safety layer (clamp, rate limit) -> sync write -> sleep until the next tick of a
fixed-rate schedule -> sync read of the state and of torque/error flags -> safety checks -> terms. The loop records
when every tick actually happened (``timing``) and logs its jitter.

``hardware.port: emulator`` (or ``emulator://mujoco``, ``emulator://first_order``) starts the Protocol 2.0 emulator
(`dexspec.hardware.emulator`) in this process and drives it exactly as it would a robot ("hardware in the loop"); see
`connect.start_port`, the one place the driver opens it.
"""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING

import numpy as np

from dexspec.core.task import StepResult
from dexspec.core.task_core import TaskCore
from dexspec.hardware.driver.bus import BusError, DynamixelBus, Reading
from dexspec.hardware.driver.connect import EMULATOR_LATENCY_MS, check_supported, start_port, start_pose
from dexspec.hardware.driver.reset import Resetter, errors_until_ok, read_until_ok
from dexspec.hardware.driver.safety import SafetyLayer, SafetyStop
from dexspec.hardware.driver.signals import SignalStop
from dexspec.hardware.driver.timing import LoopTimer
from dexspec.schema.robot_description import describe

if TYPE_CHECKING:
    from dexspec.hardware.driver.connect import Emulator  # the emulator's type, through the one module that opens it
    from dexspec.schema import Spec

log = logging.getLogger("dexspec.hardware")


class HardwareTask:
    """One D'Claw (+ object station) driven in real time; see module docstring."""

    num_envs = 1

    def __init__(self, spec: Spec, port: str | None = None, emulator: Emulator | None = None):
        from dexspec.compile.model import build_object  # lazy: the compiler (and MuJoCo) load only for a task

        check_supported(spec)
        self.spec = spec
        robot = describe(spec)  # the ranges, speed limit and start pose the simulation's robot builder reads
        assert robot.servo is not None  # check_supported: a Dynamixel robot has its servo profile
        object_range = build_object(spec).angle_range  # the object's parts only: no robot, no compiled model
        self.emulator = emulator
        latency = None
        started_here = port is None
        if port is None:
            port, latency, self.emulator = start_port(spec)
        elif emulator is not None:
            latency = EMULATOR_LATENCY_MS
        self.control_period = 1.0 / spec.robot.control_rate
        self.bus = DynamixelBus(spec, port, latency)
        self.bus.open()
        self.safety = SafetyLayer(spec, self.bus)
        try:
            self.safety.start()  # refuses a bus whose servos are not the spec's
        except Exception:
            self.bus.close()
            if started_here and self.emulator is not None:
                self.emulator.stop()
            raise
        self.signals = SignalStop(self.safety, self.bus)  # SIGTERM/SIGHUP/SIGQUIT: torque off, then exit
        self.signals.install()
        lim = self.safety.limits
        # The safety limits are the command range (the description's, as in sim); on hardware torque modes do not
        # exist (max torque unused).
        ctrl = np.stack([lim.low, lim.high], axis=1)
        self.core = TaskCore(
            spec,
            num_envs=1,
            control_period=self.control_period,
            joint_names=robot.joint_names,
            joint_range=ctrl,
            ctrl_range=ctrl,
            max_velocity=np.full(len(ctrl), robot.servo.max_velocity),
            max_torque=np.zeros(len(ctrl)),
            object_angle_range=object_range,
        )
        if self.core.terms.site_roles:
            raise BusError(
                f"spec '{spec.name}': terms need positions ({', '.join(self.core.terms.site_roles)}) that the "
                "D'Claw bus cannot measure"
            )
        self.reward_term_names = self.core.reward_term_names
        self.observation_names = self.core.observation_names
        self.observation_size = self.core.observation_size
        self.action_size = self.core.action_size
        self.timer = LoopTimer(self.control_period)
        self.resetter = Resetter(spec, self.bus, self.safety, start_pose(spec), self.timer.wait)
        self.reset_duration = 0.0
        self.resets = 0
        self.reboots: list[int] = []
        self._reading: Reading | None = None

    # ------------------------------------------------------------ VectorTask

    def reset(self, seed: int, init_angle: float | np.ndarray | None = None) -> np.ndarray:
        angle = float(self.core.begin_episode(seed, init_angle)[0])
        t0 = time.monotonic()
        self.timer.restart()
        reading, attempts = self.resetter(angle)
        took = time.monotonic() - t0
        self.resets += 1
        # the runtime charges reset_duration per reset: keep the running mean of what resets really cost
        self.reset_duration += (took - self.reset_duration) / self.resets
        self.core.initial[:] = reading.object_angle  # the angle the station really reached
        self.core.start_controls(self.safety.reference())
        self.timer.restart()
        self._reading = reading
        return self.core.observe(self.core.state(reading.positions, reading.velocities, reading.object_angle))

    def step(self, action: np.ndarray) -> StepResult:
        a, target = self.core.act(action)
        self.safety.command(target[0])
        self.timer.wait()
        reading = read_until_ok(self.bus, self.safety)
        errors = errors_until_ok(self.bus, self.safety)
        self.safety.check(reading, errors)
        self._recover_reboots(reading)
        self._reading = reading
        return self.core.finish_step(a, reading.positions, reading.velocities, reading.object_angle)

    def episode_success(self, success_signals: np.ndarray) -> np.ndarray:
        return self.core.episode_success(success_signals)

    def set_noise(self, observation: float, action: float) -> None:
        self.core.set_noise(observation, action)

    def close(self) -> None:
        """Torque off, stop the watchdog, close the port (and the in-process emulator); log the loop's timing."""
        self.signals.restore()
        if self.bus._port is not None:
            self.bus.torque_off_all()
        self.safety.stop()
        self.bus.close()
        if self.emulator is not None:
            self.emulator.stop()
        stats = self.timer.stats()
        if stats["ticks"]:
            log.info("control loop: %s", ", ".join(f"{k}={v:.4g}" for k, v in stats.items()))

    # ------------------------------------------------------------ helpers

    def _recover_reboots(self, reading: Reading) -> None:
        """A finger servo that rebooted (torque off, position kept) is re-armed at its present angle."""
        off = [i for i in self.bus.ids if not self.bus.torque_flags.get(i, True)]
        for dxl_id in off:
            k = self.bus.ids.index(dxl_id)
            last = self.safety.reference()
            last[k] = np.clip(reading.positions[k], self.safety.limits.low[k], self.safety.limits.high[k])
            self.bus.write_goals(last)
            if self.bus.set_torque([dxl_id], True):
                self.safety.emergency_stop(f"servo {dxl_id} rebooted and refuses torque; torque is off")
            if self.bus.arm_bus_watchdog([dxl_id]):  # a reboot clears the RAM, Bus Watchdog (98) included
                self.safety.emergency_stop(f"servo {dxl_id} rebooted and refuses its Bus Watchdog; torque is off")
            self.reboots.append(dxl_id)
            log.warning("servo %d rebooted during an episode; torque re-enabled at its present angle", dxl_id)


_OPEN: dict[str, list] = {}  # hardware.port -> [task, users]: one robot is one task, however often it is asked for


def build_hardware_task(spec: Spec) -> HardwareTask:
    """The task factory's entry for ``backend: hardware``; raises `BusError`/`SafetyStop` with the reason.

    The runtime asks for a training and an evaluation task; on hardware both must be the same robot (one port, one
    emulator), so while a task for ``spec.hardware.port`` is open, asking again returns it, and it really closes
    when every user has closed it.
    """
    port = spec.hardware.port if spec.hardware is not None else ""
    if port in _OPEN:
        entry = _OPEN[port]
        if entry[0].spec.model_dump() != spec.model_dump():
            raise BusError(f"hardware.port {port} is already in use by a task of another spec")
        entry[1] += 1
        return entry[0]
    task = HardwareTask(spec)
    _OPEN[port] = [task, 1]
    original_close = task.close

    def close() -> None:
        entry = _OPEN.get(port)
        if entry is not None and entry[0] is task:
            entry[1] -= 1
            if entry[1] > 0:
                return
            del _OPEN[port]
        original_close()

    task.close = close  # type: ignore[method-assign]
    return task


__all__ = ["HardwareTask", "build_hardware_task", "SafetyStop", "BusError"]
