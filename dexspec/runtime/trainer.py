"""Training entry point: spec -> run folder. See RUN_FOLDER.md for what it writes."""

from __future__ import annotations

from pathlib import Path

from ..schema import Spec


def train(spec: Spec, run_dir: Path, resume: bool = False, quiet: bool = False) -> dict:
    """Train the spec's algorithm into ``run_dir``; returns the final summary dict (summary.json)."""
    raise NotImplementedError("runtime lands with the runtime issue")
