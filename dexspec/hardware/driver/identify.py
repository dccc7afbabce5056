"""Who is on the bus: every finger id answers ping with the spec's model number, and the object servo answers.

Read-only. `SafetyLayer.start` runs `verify_servos` before any run enables torque (a servo of another model has
another control table, so every address the driver writes could mean something else on it), and the preflight
(`dexspec validate --hardware`) runs `identify` before it reads positions and error flags of the servos that answered.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, TypeVar

from dexspec.hardware import protocol as P
from dexspec.hardware.section import hardware_section
from dexspec.schema.robot_description import joint_names

if TYPE_CHECKING:
    from dexspec.hardware.driver.bus import DynamixelBus
    from dexspec.schema import Spec

_T = TypeVar("_T")


def verify_servos(spec: Spec, bus: DynamixelBus, tries: int = 10, min_s: float = 1.0) -> list[str]:
    """Problems with who is on the bus: a finger id that does not answer ping or reports another model number, an
    object servo that does not answer. Read-only; `SafetyLayer.start` runs it before any run enables torque, with
    retries over ``min_s`` seconds per servo so that a slow or lossy bus is not taken for a missing servo."""
    return identify(spec, bus, tries, min_s)[0]


def identify(spec: Spec, bus: DynamixelBus, tries: int, min_s: float = 0.0) -> tuple[list[str], set[int]]:
    """(problems, ids that answered ping): the preflight reads only the servos that answered."""
    hw = hardware_section(spec)
    joints = joint_names(spec)
    expected = hw.model_number or P.DEFAULT_MODEL_NUMBER
    names = {v: k for k, v in P.MODEL_NUMBERS.items()}
    problems: list[str] = []
    answered: set[int] = set()
    for k, dxl_id in enumerate(hw.motor_ids):
        what = f"servo id {dxl_id} (joint {joints[k]})"
        model = retry(lambda i=dxl_id: bus.ping(i), tries, min_s)
        if model is None:
            problems.append(f"{what} does not answer ping at {hw.baud} baud on {bus.port_name}")
            continue
        answered.add(dxl_id)
        if model != expected:
            problems.append(
                f"{what} reports model number {model} ({names.get(model, 'unknown')}), expected "
                f"{expected} ({names.get(expected, 'hardware.model_number')})"
            )
    obj = hw.object_motor_id
    if retry(lambda: bus.ping(obj), tries, min_s) is None:
        problems.append(f"object servo id {obj} (hardware.object_motor_id) does not answer ping")
    else:
        answered.add(obj)
    return problems, answered


def retry(fn: Callable[[], _T | None], tries: int = 3, min_s: float = 0.0) -> _T | None:
    """``fn()`` until it is not None: at least ``tries`` times, and for at least ``min_s`` seconds."""
    deadline = time.monotonic() + min_s
    k = 0
    while k < tries or time.monotonic() < deadline:
        value = fn()
        if value is not None:
            return value
        k += 1
    return None
