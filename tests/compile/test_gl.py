"""The OpenGL backend: EGL on headless Linux before dm_control is imported (no GLFW warning on every command),
nothing chosen where a display exists or the user chose one."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from conftest import SPECS

HEADLESS = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
PROBE = "import os, dexspec.compile; print(os.environ.get('MUJOCO_GL'))"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the headless default is Linux's")
def test_a_headless_command_prints_no_glfw_warning() -> None:
    code = "from dexspec.cli import main; main()"
    result = subprocess.run(
        [sys.executable, "-c", code, "compile", str(SPECS / "valve_npg.yaml"), "--info"],
        env=HEADLESS,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert "GLFW" not in result.stderr


def test_the_backend_is_chosen_only_where_none_is_and_no_display_exists() -> None:
    def backend(env: dict[str, str]) -> str:
        return subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True).stdout.strip()

    assert backend({**HEADLESS, "DISPLAY": ":0"}) == "None"
    assert backend({**HEADLESS, "MUJOCO_GL": "osmesa"}) == "osmesa"
    if sys.platform.startswith("linux"):
        assert backend(HEADLESS) == "egl"
