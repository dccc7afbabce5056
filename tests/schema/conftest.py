"""Fixtures for spec-language tests: a scratch copy of specs/ where malformed specs are written one per test."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

import pytest
from conftest import SPECS

from dexspec.schema.errors import Problem
from dexspec.schema.loader import check_spec

SHIPPED = sorted(SPECS.glob("*.yaml"))


class SpecDir:
    """specs/ copied into a temp folder (so malformed files can include valve_npg and the config groups)."""

    def __init__(self, root: Path):
        self.root = root
        for item in SPECS.iterdir():
            if item.is_dir() and item.name != "demos":
                shutil.copytree(item, root / item.name)
            elif item.suffix == ".yaml":
                shutil.copy(item, root / item.name)

    def write(self, name: str, text: str) -> Path:
        path = self.root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path

    def problems(self, name: str, overrides: tuple[str, ...] = (), require_demos: bool = True) -> list[Problem]:
        return check_spec(self.root / name, overrides, require_demos=require_demos).problems


@pytest.fixture
def spec_dir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> SpecDir:
    monkeypatch.chdir(tmp_path)  # file names in messages are then relative: "bad.yaml", "reward/valve.yaml"
    return SpecDir(tmp_path)
