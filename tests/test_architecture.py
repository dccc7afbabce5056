"""The layering of pyproject.toml's import-linter contracts holds, and a violating import would be caught."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO


def lint_imports(root: Path) -> subprocess.CompletedProcess[str]:
    """``lint-imports`` on the package under ``root`` with the repository's contracts."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    script = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
    return subprocess.run(
        [sys.executable, "-c", script, "--config", str(REPO / "pyproject.toml"), "--no-cache"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_the_package_keeps_its_import_contracts() -> None:
    result = lint_imports(REPO)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "BROKEN" not in result.stdout


def copy_packages(root: Path) -> None:
    """Both root packages the contracts name, without byte code, into ``root``."""
    for package in ("dexspec", "studies"):
        shutil.copytree(REPO / package, root / package, ignore=shutil.ignore_patterns("__pycache__", "results"))


@pytest.mark.slow
def test_a_runtime_module_importing_the_simulator_breaks_the_contract(tmp_path: Path) -> None:
    copy_packages(tmp_path)
    sampler = tmp_path / "dexspec" / "runtime" / "sampler.py"
    sampler.write_text(sampler.read_text() + "\nfrom dexspec.compile.sim_task import SimVectorTask  # noqa\n")
    result = lint_imports(tmp_path)
    assert result.returncode != 0
    assert "dexspec.runtime is not allowed to import dexspec.compile" in result.stdout


@pytest.mark.slow
def test_the_product_importing_the_studies_breaks_the_contract(tmp_path: Path) -> None:
    copy_packages(tmp_path)
    report = tmp_path / "dexspec" / "analysis" / "report.py"
    report.write_text(report.read_text() + "\nfrom studies.verdicts import judge  # noqa\n")
    result = lint_imports(tmp_path)
    assert result.returncode != 0
    assert "dexspec is not allowed to import studies" in result.stdout
    assert "dexspec.analysis.report -> studies.verdicts" in result.stdout


@pytest.mark.slow
def test_the_emulator_importing_the_driver_breaks_the_contract(tmp_path: Path) -> None:
    copy_packages(tmp_path)
    servo = tmp_path / "dexspec" / "hardware" / "emulator" / "servo.py"
    servo.write_text(servo.read_text() + "\nfrom dexspec.hardware.driver.bus import BusError  # noqa\n")
    result = lint_imports(tmp_path)
    assert result.returncode != 0
    assert "dexspec.hardware.emulator is not allowed to import dexspec.hardware.driver" in result.stdout
    assert "dexspec.hardware.emulator.servo -> dexspec.hardware.driver.bus" in result.stdout


@pytest.mark.slow
def test_a_driver_module_other_than_connect_importing_the_emulator_breaks_the_contract(tmp_path: Path) -> None:
    copy_packages(tmp_path)
    safety = tmp_path / "dexspec" / "hardware" / "driver" / "safety.py"
    safety.write_text(safety.read_text() + "\nfrom dexspec.hardware.emulator import Emulator  # noqa\n")
    result = lint_imports(tmp_path)
    assert result.returncode != 0
    assert "dexspec.hardware.driver is not allowed to import dexspec.hardware.emulator" in result.stdout
    assert "dexspec.hardware.driver.safety -> dexspec.hardware.emulator" in result.stdout
