"""`dexspec run --resume SWEEP`: a killed sweep finishes with the metrics of an uninterrupted one; a changed sweep is
refused, naming what changed."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app

TINY = [
    "algorithm.iterations=4",
    "algorithm.trajectories_per_iter=8",
    "algorithm.horizon=10",
    "evaluation.rollouts=2",
    "evaluation.stop_when_trained=false",
]


def metrics(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv") as f:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]


def sweep_args(sweep_dir: Path, seeds: str = "0,1,2") -> list[str]:
    return [
        "run",
        str(SPECS / "valve_npg.yaml"),
        f"seed={seeds}",
        *TINY,
        f"hydra.sweep.dir={sweep_dir}",
        "-m",
        "--quiet",
    ]


@pytest.mark.slow
def test_a_sweep_killed_in_its_second_job_resumes_to_the_uninterrupted_metrics(tmp_path: Path) -> None:
    reference = tmp_path / "reference"
    done = CliRunner().invoke(app, sweep_args(reference))
    assert done.exit_code == 0, done.output

    killed = tmp_path / "killed"
    child = subprocess.Popen(
        [sys.executable, "-c", "from dexspec.cli import main; main()", *sweep_args(killed)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and child.poll() is None:
            # job 1 has checkpointed an iteration (metrics.csv gets its row just before the checkpoint is written)
            if (killed / "1" / "checkpoints" / "latest.pt").is_file():
                break
            time.sleep(0.05)
        assert child.poll() is None, "the sweep ended before it could be killed in its second job"
        os.killpg(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    assert json.loads((killed / "0" / "summary.json").read_text())["finished"]
    assert not (killed / "2").exists()

    resumed = CliRunner().invoke(app, ["run", "--resume", str(killed), "--quiet"])
    assert resumed.exit_code == 0, resumed.output
    assert "job 0: finished already" in resumed.output
    assert "job 1: resumed from its checkpoint" in resumed.output and "job 2: run" in resumed.output
    for job in ("0", "1", "2"):
        assert metrics(killed / job) == metrics(reference / job), job
    assert (killed / "2" / ".hydra" / "overrides.yaml").is_file()  # report and diff label the job as Hydra would


@pytest.mark.slow
def test_a_resume_with_a_changed_override_is_refused_naming_it(tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    args = sweep_args(sweep, seeds="0,1")
    args[args.index("algorithm.iterations=4")] = "algorithm.iterations=1"
    assert CliRunner().invoke(app, args).exit_code == 0
    refused = CliRunner().invoke(app, ["run", "--resume", str(sweep), "seed=0,1,3", *TINY, "--quiet"])
    assert refused.exit_code == 1
    assert "new override 'seed=0,1,3'" in refused.output and "override 'seed=0,1' left out" in refused.output


@pytest.mark.slow
def test_a_resume_after_the_spec_file_changed_is_refused_naming_the_field(tmp_path: Path) -> None:
    specs = tmp_path / "specs"
    import shutil

    shutil.copytree(SPECS, specs, ignore=shutil.ignore_patterns("demos"))
    sweep = tmp_path / "sweep"
    args = sweep_args(sweep, seeds="0,1")
    args[1] = str(specs / "valve_npg.yaml")
    args[args.index("algorithm.iterations=4")] = "algorithm.iterations=1"
    assert CliRunner().invoke(app, args).exit_code == 0
    spec_file = specs / "valve_npg.yaml"
    spec_file.write_text(spec_file.read_text().replace("gamma: 0.995", "gamma: 0.99"))
    refused = CliRunner().invoke(app, ["run", "--resume", str(sweep), "--quiet"])
    assert refused.exit_code == 1
    assert "algorithm.gamma: 0.995 -> 0.99" in refused.output
