"""Shared fixtures: a D'Claw valve spec on the hardware backend, and an emulator of its bus."""

from __future__ import annotations

import pytest

from hardware.hardware_helpers import hw_spec


@pytest.fixture
def spec():
    return hw_spec()


@pytest.fixture
def emulator(spec, monkeypatch):
    """A pty emulator for tests that drive the unmodified SDK against it (real-time: mark them ``realtime``).

    The SDK's reply timeout is raised from 34 ms to about 200 ms: on a loaded host the emulator thread may wait that
    long for a CPU, and these tests are about what the servos answer, not how fast."""
    import dynamixel_sdk.port_handler

    from dexspec.hardware.emulator import Emulator

    monkeypatch.setattr(dynamixel_sdk.port_handler, "LATENCY_TIMER", 100)
    with Emulator(spec, plant="first_order") as emu:
        yield emu
