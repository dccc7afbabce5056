"""Hardware backend: the D'Claw on Dynamixel Protocol 2.0 servos, and an emulator of that bus.

``build_hardware_task(spec)`` is what ``dexspec.launch.tasks.make_task`` calls for ``backend: hardware``. Layout:

- ``driver/``: the Dynamixel driver (``dynamixel_sdk`` bus, servo identity checks, safety layer and watchdog,
  scripted reset, signal stop, fixed-rate loop, the VectorTask, preflight, kinesthetic recording);
- ``emulator/``: the virtual robot behind ``emulator://`` URLs (servos, MuJoCo or first-order plant, pty and
  in-process links);
- shared by both: ``protocol`` (bytes on the wire, X-series control table), ``calibration`` (ticks <-> radians),
  ``section`` (the spec's hardware section), ``ports`` (the ``emulator://`` URL grammar and the faults it names,
  the registry of ``inproc://`` links).

The emulator never imports the driver, and the driver imports the emulator only in ``driver.connect.start_port``,
to open an ``emulator://`` port (contracts in pyproject.toml). The functions below import lazily: importing this
package opens no port and imports neither the driver, the emulator nor MuJoCo.

Without a robot, ``hardware.port: emulator://mujoco`` (or ``first_order``; add ``?lockstep=1`` for an emulator that
ignores host timing: physics advances one control tick per state read and replies never wait on a thread,
``?missing=21&drop=0.1`` etc. for faults, see ``ports.py``) runs everything in-process.

Safety stops latch: after the watchdog or any limit has cut torque, nothing in the process enables torque again
(not a reset, not a retry) until a person starts the run again or calls ``SafetyLayer.clear_stop``
(see ``driver.safety``).
"""

from __future__ import annotations


def build_hardware_task(spec):
    """The spec's hardware `VectorTask` (num_envs = 1)."""
    from dexspec.hardware.driver.task import build_hardware_task as _build

    return _build(spec)


def run_preflight(spec):
    from dexspec.hardware.driver.preflight import run_preflight as _run

    return _run(spec)


def estimate_robot_time_s(spec) -> float:
    from dexspec.hardware.driver.preflight import estimate_robot_time_s as _est

    return _est(spec)


__all__ = ["build_hardware_task", "run_preflight", "estimate_robot_time_s"]
