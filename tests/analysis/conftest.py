from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from conftest import REPO

from analysis.fakerun import write_run
from dexspec.schema.loader import load_spec


@pytest.fixture
def spec_dir(tmp_path: Path) -> Path:
    """A private copy of specs/ (config groups included) that a test may edit."""
    target = tmp_path / "specs"
    shutil.copytree(REPO / "specs", target, ignore=shutil.ignore_patterns("demos"))
    (target / "demos").mkdir()
    return target


@pytest.fixture
def valve_dump() -> dict:
    return load_spec(REPO / "specs" / "valve_npg.yaml").model_dump(mode="json")


def make_sweep(
    root: Path,
    base: dict,
    groups: dict[str, dict],
    seeds: list[int],
    finals: dict[str, list[float]],
    iterations: int = 6,
) -> Path:
    """A Hydra-like multirun folder: one numbered job per (group, seed), with .hydra/overrides.yaml.

    ``finals[group][i]`` is the final eval success (and, x100, the final return) of seed i; curves ramp linearly
    from the random return (-20) to it.
    """
    job = 0
    for label, changes in groups.items():
        for i, seed in enumerate(seeds):
            spec = {**base, "seed": seed, **changes}
            final = finals[label][i]
            returns = [-20.0 + (100.0 * final + 20.0) * k / iterations for k in range(1, iterations + 1)]
            success = [final * k / iterations for k in range(1, iterations + 1)]
            run = write_run(
                root / str(job),
                spec,
                returns,
                success,
                seed,
                random_return=-20.0,
                trained_at=iterations - 1 if final >= 0.5 else None,
            )
            (run / ".hydra").mkdir()
            (run / ".hydra" / "overrides.yaml").write_text(f"- {label}\n- seed={seed}\n")
            job += 1
    return root
