"""What every test folder shares: where the repository and its specs are, and how a test loads a shipped spec."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SPECS = REPO / "specs"


def load(name: str, *overrides: str):
    """The shipped spec ``specs/NAME`` with overrides, validated (demo files not required)."""
    from dexspec.schema.loader import load_spec

    return load_spec(SPECS / name, list(overrides), require_demos=False)


@pytest.fixture(scope="session")
def valve_spec():
    return load("valve_npg.yaml")
