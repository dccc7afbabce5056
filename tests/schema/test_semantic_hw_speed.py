"""`dexspec validate` refuses hardware limits looser than the robot profile the simulation trains under."""

from __future__ import annotations

import pytest
from conftest import REPO

from dexspec.schema.errors import SpecError
from dexspec.schema.loader import load_spec


def test_the_shipped_hardware_spec_is_the_profile_or_tighter() -> None:
    spec = load_spec(REPO / "specs" / "valve_hw.yaml")
    assert spec.hardware is not None and spec.hardware.safety.max_velocity <= 2.0944


def test_a_looser_speed_limit_is_refused_with_the_profile_named() -> None:
    with pytest.raises(SpecError) as caught:
        load_spec(REPO / "specs" / "valve_hw.yaml", ["hardware.safety.max_velocity=4.0"])
    message = str(caught.value)
    assert "hardware.safety.max_velocity: 4 rad/s is looser than the dclaw profile's joint speed limit 2.094" in message
