"""The spec's ``hardware`` section, for the hardware modules: the schema makes it optional (simulation specs have
none), and every module here needs it, so each asks through one function that says what is missing."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dexspec.core.task import TaskError

if TYPE_CHECKING:
    from dexspec.schema import Spec
    from dexspec.schema.models import Hardware


def hardware_section(spec: Spec) -> Hardware:
    """``spec.hardware``; a `TaskError` naming the spec when it has none.

    For an MJCF object the servo that measures its state joint is the one its ``object.sensors`` declares: the
    section comes back with that id as ``object_motor_id``, the one field every hardware module reads."""
    from dexspec.schema.object_file import sensor_id

    if spec.hardware is None:
        raise TaskError(f"spec '{spec.name}': the hardware backend needs a 'hardware' section (port, baud, motor_ids)")
    sensor = sensor_id(spec)
    if sensor is not None and sensor != spec.hardware.object_motor_id:
        return spec.hardware.model_copy(update={"object_motor_id": sensor})
    return spec.hardware


def object_scale(spec: Spec) -> float:
    """The object servo's reading per radian in its joint's unit: a slide's ``metres_per_rad``, else 1."""
    from dexspec.schema.bodies import MjcfObject

    obj = spec.object
    sensor = obj.sensors.get(obj.joint) if isinstance(obj, MjcfObject) else None
    return 1.0 if sensor is None or sensor.metres_per_rad is None else float(sensor.metres_per_rad)
