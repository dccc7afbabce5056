"""Shared fixtures: a D'Claw valve spec on the hardware backend, and an emulator of its bus."""

from __future__ import annotations

import pytest

from hardware.hardware_helpers import hw_spec


@pytest.fixture
def spec():
    return hw_spec()


@pytest.fixture
def emulator(spec):
    from dexspec.hardware.emulator import Emulator

    with Emulator(spec, plant="first_order") as emu:
        yield emu
