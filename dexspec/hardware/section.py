"""The spec's ``hardware`` section, for the hardware modules: the schema makes it optional (simulation specs have
none), and every module here needs it, so each asks through one function that says what is missing."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dexspec.core.task import TaskError

if TYPE_CHECKING:
    from dexspec.schema import Spec
    from dexspec.schema.models import Hardware


def hardware_section(spec: Spec) -> Hardware:
    """``spec.hardware``; a `TaskError` naming the spec when it has none."""
    if spec.hardware is None:
        raise TaskError(f"spec '{spec.name}': the hardware backend needs a 'hardware' section (port, baud, motor_ids)")
    return spec.hardware
