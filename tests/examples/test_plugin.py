"""The worked example of docs/plugins.md, as a user runs it: install examples/plugin, validate, train with its term.

The package is installed by pip (``--target`` a temporary folder, ``--no-deps --no-build-isolation``: it reuses this
environment's setuptools, numpy, torch and MuJoCo and needs no network) and put on ``PYTHONPATH`` of the
subprocesses, so dexspec finds it only as any installed plugin is found: ``importlib.metadata`` reading the
``dexspec.terms`` entry point from the ``.dist-info`` pip wrote, and the facts file pip installed beside the module.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from conftest import SPECS

from examples.installed import install_example, run

TERM = "+reward.effort={term: joint_effort_penalty, weight: -0.1, params: {free: 0.2}}"
TINY = ["algorithm.iterations=2", "algorithm.trajectories_per_iter=12", "algorithm.horizon=12", "evaluation.rollouts=2"]
CLI = "from dexspec.cli import main; main()"


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The example term plugin, installed by pip into a folder of its own."""
    return install_example("plugin", tmp_path_factory.mktemp("plugin"))


@pytest.mark.slow
def test_the_installed_example_plugin_is_found_by_its_entry_point_metadata(site: Path) -> None:
    assert list(site.glob("dexspec_example_terms-0.1.0.dist-info/entry_points.txt"))
    probe = "from importlib.metadata import entry_points; print([e.value for e in entry_points(group='dexspec.terms')])"
    assert run(site, "-c", probe).stdout.strip() == "['dexspec_example_terms.terms']"
    out = run(site, "-c", CLI, "validate", str(SPECS / "valve_npg.yaml"), TERM)
    assert out.returncode == 0, out.stdout + out.stderr
    shown = run(site, "-c", CLI, "show", str(SPECS / "valve_npg.yaml"), "--overrides").stdout
    assert "joint_effort_penalty" in shown and "[dexspec-example-terms]" in shown


@pytest.mark.slow
def test_training_with_the_plugin_term_logs_its_reward_column(site: Path, tmp_path: Path) -> None:
    folder = tmp_path / "run"
    args = ["-c", CLI, "run", str(SPECS / "valve_npg.yaml"), TERM, *TINY, f"hydra.run.dir={folder}", "--quiet"]
    out = run(site, *args, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    with open(folder / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and "reward.effort" in rows[0]
    # weight -0.1 times a cost >= 0 that an untrained Gaussian policy's actions (|a| > 0.2 often) make positive
    effort = [float(r["reward.effort"]) for r in rows]
    assert all(e < 0 for e in effort), effort
    assert all(float(r["reward.angle_error"]) < 0 for r in rows)  # the built-in terms beside it, as before
