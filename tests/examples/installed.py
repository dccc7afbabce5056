"""The example plugin packages installed the way a user installs one: pip, into a folder of their own, from a copy
of the source (no build output in the checkout), and dexspec run in a subprocess that sees only that folder."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from conftest import REPO


def install_example(name: str, root: Path) -> Path:
    """pip-install examples/<name> into ``root``/site; returns that folder (put it on PYTHONPATH)."""
    ignore = shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    shutil.copytree(REPO / "examples" / name, root / "src", ignore=ignore)
    install = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--no-index"]
    subprocess.run([*install, "--target", str(root / "site"), str(root / "src")], check=True, timeout=300)
    return root / "site"


def run(site: Path, *args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``python ARGS`` from the repository with the installed example on the path."""
    env = {**os.environ, "PYTHONPATH": str(site), "MUJOCO_GL": "egl"}
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=REPO, env=env, timeout=timeout)
