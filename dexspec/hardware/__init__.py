"""Hardware backend: the D'Claw on Dynamixel Protocol 2.0 servos, and an emulator of that bus.

``build_hardware_task(spec)`` is what ``dexspec.launch.tasks.make_task`` calls for ``backend: hardware``. Modules:
``protocol`` (bytes on the wire, X-series control table), ``calibration`` (ticks <-> radians), ``emulator`` +
``physics`` + ``faults`` + ``link`` (a virtual robot on a pty or an in-process link, MuJoCo or first-order plant,
fault injection and the one parser of emulator URLs), ``bus``
(dynamixel_sdk driver), ``safety`` + ``reset`` (limits, current limiting, watchdog, scripted reset), ``timing``
(fixed-rate loop, jitter), ``task`` (the VectorTask), ``preflight`` (``dexspec validate --hardware``, robot-time
estimate), ``record`` (kinesthetic demos). Imports are lazy: importing this package opens no port, imports no MuJoCo.

Without a robot, ``hardware.port: emulator://mujoco`` (or ``first_order``; add ``?lockstep=1`` for an emulator that
ignores host timing: physics advances one control tick per state read and replies never wait on a thread,
``?missing=21&drop=0.1`` etc. for faults, see ``faults.py``) runs everything in-process.

Safety stops latch: after the watchdog or any limit has cut torque, nothing in the process enables torque again
(not a reset, not a retry) until a person starts the run again or calls ``SafetyLayer.clear_stop`` (see ``safety``).
"""

from __future__ import annotations


def build_hardware_task(spec):
    """The spec's hardware `VectorTask` (num_envs = 1)."""
    from dexspec.hardware.task import build_hardware_task as _build

    return _build(spec)


def run_preflight(spec):
    from dexspec.hardware.preflight import run_preflight as _run

    return _run(spec)


def estimate_robot_time_s(spec) -> float:
    from dexspec.hardware.preflight import estimate_robot_time_s as _est

    return _est(spec)


__all__ = ["build_hardware_task", "run_preflight", "estimate_robot_time_s"]
