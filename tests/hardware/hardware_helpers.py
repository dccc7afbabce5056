"""Spec helpers shared by the hardware tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

from conftest import SPECS

from dexspec.schema.loader import load_spec

LOCKSTEP = "emulator://first_order?lockstep=1"


def hw_spec(*overrides: str, port: str = LOCKSTEP, name: str = "valve_npg.yaml"):
    """The paper's valve spec on the hardware backend, talking to an in-process emulator.

    The default port is a lockstep emulator (in-process link, one physics tick per state read): nothing in a test
    that uses it depends on how busy the host is. Tests of real-time behaviour pass a plain ``emulator://`` port and
    are marked ``realtime``.
    """
    return load_spec(SPECS / name, ["backend=hardware", f"+hardware.port='{port}'", *overrides])
