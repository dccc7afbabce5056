"""Shared helpers of the compiler tests: load a spec of specs/ by file name, with overrides."""

from __future__ import annotations

from pathlib import Path

import pytest

SPECS = Path(__file__).resolve().parents[2] / "specs"


def load(name: str, *overrides: str):
    from dexspec.schema.loader import load_spec

    return load_spec(SPECS / name, list(overrides), require_demos=False)


@pytest.fixture(scope="session")
def valve_spec():
    return load("valve_npg.yaml")
