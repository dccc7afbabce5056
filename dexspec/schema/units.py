"""Physical quantities with units, normalized once at load time.

Specs are written by people, so angles may be given as ``180deg``, ``3.14159rad`` or a bare number (radians) and
durations as ``4s`` or ``250ms``. Every consumer of a validated spec sees plain SI floats (radians, seconds, hertz),
which is why the conversion lives here, in the schema, and nowhere else.
"""

from __future__ import annotations

import math
import re
from typing import Annotated, Any

from pydantic import BeforeValidator, PlainSerializer

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_QUANTITY = re.compile(rf"^\s*({_NUMBER})\s*([a-zA-Z]*)\s*$")

ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0, "": 1.0}
DURATION_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "min": 60.0, "h": 3600.0, "": 1.0}
FREQUENCY_UNITS = {"hz": 1.0, "khz": 1e3, "": 1.0}


def _parse(value: Any, units: dict[str, float], kind: str, examples: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"expected {kind} ({examples}), got a boolean")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite {kind}, got {value}")
        return float(value)
    if isinstance(value, str):
        match = _QUANTITY.match(value)
        if match:
            number, unit = match.group(1), match.group(2).lower()
            if unit in units:
                return float(number) * units[unit]
            known = ", ".join(u for u in units if u)
            raise ValueError(f"unknown unit '{match.group(2)}' for {kind}; expected one of: {known} ({examples})")
    raise ValueError(f"expected {kind} ({examples}), got {value!r}")


def parse_angle(value: Any) -> float:
    """Radians from ``180deg``, ``3.14rad`` or a bare number (radians)."""
    return _parse(value, ANGLE_UNITS, "an angle", "e.g. 180deg, 3.14159rad, or a number in radians")


def parse_duration(value: Any) -> float:
    """Seconds from ``4s``, ``250ms`` or a bare number (seconds)."""
    return _parse(value, DURATION_UNITS, "a duration", "e.g. 4s, 250ms, or a number in seconds")


def parse_frequency(value: Any) -> float:
    """Hertz from ``10Hz``, ``1kHz`` or a bare number (hertz)."""
    return _parse(value, FREQUENCY_UNITS, "a frequency", "e.g. 10Hz, 1kHz, or a number in hertz")


def format_angle(radians: float) -> str:
    """The canonical written form: degrees, since that is what people read."""
    return f"{math.degrees(radians):.6g}deg"


Angle = Annotated[float, BeforeValidator(parse_angle)]
Duration = Annotated[float, BeforeValidator(parse_duration)]
Frequency = Annotated[float, BeforeValidator(parse_frequency)]
# The same, but serialized back with units (used for round-trips in `dexspec show`).
AngleOut = Annotated[float, BeforeValidator(parse_angle), PlainSerializer(format_angle, when_used="json")]
