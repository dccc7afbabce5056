"""From a spec to a port to drive: whether the spec can run on hardware, the start pose, and the port itself.

`start_port` is the one place the driver reaches into the emulator (`dexspec.hardware.emulator`): a spec whose
``hardware.port`` is ``emulator://...`` gets an emulator started in this process, and the driver then talks to it
over its pty or in-process link exactly as it would to a USB2Dynamixel adapter. The import there is lazy on purpose:
a robot's port never loads the emulator (nor, through its plant, MuJoCo), and nothing else in the driver needs it,
which is what the import contract in pyproject.toml holds ("the driver imports the emulator only to open an
emulator:// port").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from dexspec.hardware.driver.bus import BusError
from dexspec.hardware.ports import is_emulator_port, parse_emulator_url
from dexspec.hardware.section import hardware_section
from dexspec.schema.robot_description import describe

if TYPE_CHECKING:
    from dexspec.hardware.emulator import Emulator  # for annotations; `task` takes the type from here too
    from dexspec.schema import Spec

HARDWARE_ACTION_MODES = ("position", "velocity", "acceleration")
EMULATOR_LATENCY_MS = 5.0  # reply timeout ~12 ms: the emulator shares CPUs with the control loop


def start_port(spec: Spec) -> tuple[str, float | None, Emulator | None]:
    """(device path, adapter latency ms, emulator or None) for ``spec.hardware.port``."""
    hw = hardware_section(spec)
    port = hw.port
    if not is_emulator_port(port):
        return port, None, None
    plant, faults, lockstep = parse_emulator_url(port, [*hw.motor_ids, hw.object_motor_id])
    # The driver's only import of the emulator (see the module docstring): lazy, so a real robot never loads it.
    from dexspec.hardware.emulator import Emulator

    emu = Emulator(
        spec,
        plant=plant,
        faults=faults,
        seed=spec.seed,
        q0=start_pose(spec),
        lockstep_dt=1.0 / spec.robot.control_rate if lockstep else None,
        link="inproc" if lockstep else "pty",  # lockstep: nothing, replies included, waits on the host's scheduler
    )
    return emu.start(), EMULATOR_LATENCY_MS, emu


def start_pose(spec: Spec) -> np.ndarray:
    """The pose a reset puts the fingers in: the robot description's default pose clamped to the commanded ranges,
    the pose the simulation's robot builder starts in too (no model is built for it)."""
    robot = describe(spec)
    return np.asarray(robot.start_pose(robot.commanded(spec.robot.joint_limits)), dtype=float)


def check_supported(spec: Spec) -> None:
    """Raise `BusError` (one line) if the spec cannot run on hardware: robot, hardware section, action mode, ids."""
    robot = describe(spec)
    if not robot.hardware_available:
        raise BusError(
            f"robot.type '{spec.robot.type}': the hardware backend is not available yet (a Dynamixel robot: "
            "dclaw or an MJCF robot with a servo profile)"
        )
    if spec.hardware is None:
        raise BusError("backend: hardware needs a 'hardware' section (port, baud, motor_ids, ...)")
    if spec.action.mode not in HARDWARE_ACTION_MODES:
        raise BusError(
            f"action.mode '{spec.action.mode}' is not supported on hardware "
            f"(expected one of: {', '.join(HARDWARE_ACTION_MODES)})"
        )
    if len(spec.hardware.motor_ids) != len(robot.joints):
        raise BusError(
            f"hardware.motor_ids: {len(robot.joints)} ids expected (one per joint, order "
            f"{', '.join(robot.joint_names)}), got {len(spec.hardware.motor_ids)}"
        )
