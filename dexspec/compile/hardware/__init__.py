"""Hardware backend: the D'Claw on Dynamixel Protocol 2.0 servos, and an emulator of that bus.

``build_hardware_task(spec)`` is what ``dexspec.compile.make_task`` calls for ``backend: hardware``. Modules:
``protocol`` (bytes on the wire), ``emulator`` + ``physics`` (virtual robot on a pty), ``bus`` (dynamixel_sdk
driver), ``safety`` + ``reset`` (limits, watchdog, scripted reset), ``task`` (VectorTask), ``preflight``
(``dexspec validate --hardware``), ``record`` (kinesthetic demos). Imports are lazy: importing this package does
not open ports or import MuJoCo.
"""

from __future__ import annotations


def build_hardware_task(spec):
    """The spec's hardware `VectorTask` (num_envs = 1)."""
    from .task import build_hardware_task as _build

    return _build(spec)


def run_preflight(spec):
    from .preflight import run_preflight as _run

    return _run(spec)


def estimate_robot_time_s(spec) -> float:
    from .preflight import estimate_robot_time_s as _est

    return _est(spec)


__all__ = ["build_hardware_task", "run_preflight", "estimate_robot_time_s"]
