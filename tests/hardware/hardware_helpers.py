"""Spec helpers shared by the hardware tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

from conftest import SPECS

from dexspec.schema.loader import load_spec


def hw_spec(*overrides: str, port: str = "emulator://first_order", name: str = "valve_npg.yaml"):
    """The paper's valve spec on the hardware backend, talking to an in-process emulator."""
    return load_spec(SPECS / name, ["backend=hardware", f"+hardware.port='{port}'", *overrides])
