"""What produced a run, for `summary.json`: the code version and the demonstrations it learned from.

Two runs of one spec that differ in code or in demo file are not the same experiment; `dexspec diff` shows both as
changes. The code version is the git commit (and whether the checkout had uncommitted changes) when dexspec runs from
a checkout, else the installed package version.
"""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path
from typing import Any

import dexspec


def code_version() -> dict[str, Any]:
    """``{"version", "git_commit", "git_dirty"}``; the git fields are None outside a checkout or without git."""
    root = Path(dexspec.__file__).resolve().parent.parent
    out: dict[str, Any] = {"version": dexspec.__version__, "git_commit": None, "git_dirty": None}
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if commit.returncode != 0:
            return out
        status = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no", "--", "dexspec"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return out
    out["git_commit"] = commit.stdout.strip()
    out["git_dirty"] = bool(status.stdout.strip()) if status.returncode == 0 else None
    return out


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def demo_files(spec) -> dict[str, str]:
    """``{path: sha256}`` of every demo file the spec trains on (empty for scratch runs)."""
    path = spec.algorithm.dapg.demos
    if spec.algorithm.name not in ("dapg", "bc") or not path or not Path(path).exists():
        return {}
    return {str(path): file_sha256(Path(path))}
