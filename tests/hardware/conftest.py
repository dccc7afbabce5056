"""Shared fixtures: a D'Claw valve spec on the hardware backend, and an emulator of its bus."""

from __future__ import annotations

from pathlib import Path

import pytest

from dexspec.schema.loader import load_spec

SPECS = Path(__file__).resolve().parents[2] / "specs"


def hw_spec(*overrides: str, port: str = "emulator://first_order"):
    return load_spec(SPECS / "valve_npg.yaml", ["backend=hardware", f"+hardware.port='{port}'", *overrides])


@pytest.fixture
def spec():
    return hw_spec()


@pytest.fixture
def emulator(spec):
    from dexspec.compile.hardware.emulator import Emulator

    with Emulator(spec, plant="first_order") as emu:
        yield emu
