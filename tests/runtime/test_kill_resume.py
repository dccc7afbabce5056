"""A run killed with SIGKILL mid-training resumes and ends exactly like an uninterrupted run (real simulation)."""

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

from dexspec.core.mcap_io import read_messages
from dexspec.launch.tasks import make_task
from dexspec.runtime.trainer import train
from dexspec.schema.loader import load_spec

SPEC = SPECS / "valve_npg.yaml"
OVERRIDES = [
    "algorithm.iterations=8",
    "algorithm.trajectories_per_iter=12",
    "algorithm.horizon=12",
    "evaluation.rollouts=2",
    "evaluation.every=2",
    "++evaluation.stop_when_trained=false",
    "seed=5",
]

CHILD = """
import sys
from pathlib import Path
from dexspec.launch.tasks import make_task
from dexspec.runtime.trainer import train
from dexspec.schema.loader import load_spec
spec = load_spec(sys.argv[1], sys.argv[3:])
train(spec, Path(sys.argv[2]), make_task, quiet=True)
"""


def rows_without_time(run: Path) -> list[dict[str, str]]:
    with open(run / "metrics.csv") as f:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(f)]


def episode_messages(run: Path) -> list[tuple[str, dict]]:
    return list(read_messages(run / "episodes.mcap"))


@pytest.mark.slow
def test_sigkill_then_resume_matches_uninterrupted_run(tmp_path):
    spec = load_spec(SPEC, OVERRIDES)
    reference = tmp_path / "reference"
    train(spec, reference, make_task, quiet=True)

    killed = tmp_path / "killed"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(SPEC), str(killed), *OVERRIDES],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 120
    while time.time() < deadline:  # wait until a few iterations are committed, then kill without warning
        metrics = killed / "metrics.csv"
        if metrics.exists() and len(metrics.read_text().splitlines()) >= 4:
            break
        time.sleep(0.05)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    done_before_kill = len(rows_without_time(killed))
    assert 3 <= done_before_kill < 8, "the kill must land mid-run for this test to mean anything"

    # The torn MCAP file is readable up to its last complete chunk.
    assert len(episode_messages(killed)) > 0

    summary = train(spec, killed, make_task, resume=True, quiet=True)
    assert summary["finished"] and summary["iterations"] == 8
    assert rows_without_time(killed) == rows_without_time(reference)
    # ... including the evaluation rollouts' task metrics
    reference_rows = rows_without_time(reference)
    for column in ("eval_hold", "eval_final_error", "eval_min_error", "eval_peak_object_speed"):
        assert all(r[column] != "" for r in reference_rows if r["eval_success"] != ""), column
    uninterrupted = json.loads((reference / "summary.json").read_text())
    for key in ("chance", "confirmations", "final_eval", "trained", "env_steps_to_trained"):
        assert summary[key] == uninterrupted[key], key
    assert episode_messages(killed) == episode_messages(reference)


CLI = "import sys; from dexspec.cli import main; sys.argv = ['dexspec', *sys.argv[1:]]; main()"


@pytest.mark.slow
def test_ctrl_c_finishes_the_iteration_and_exits_130(tmp_path):
    """`dexspec run` stopped by Ctrl-C: the iteration finishes and is saved, one line says how to resume, and the exit
    code is 130 (not 0), so a script or a launcher knows the run did not finish."""
    run = tmp_path / "interrupted"
    child = subprocess.Popen(
        [sys.executable, "-c", CLI, "run", str(SPEC), *OVERRIDES, f"hydra.run.dir={run}", "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 120
    while time.time() < deadline and not (run / "metrics.csv").exists():
        time.sleep(0.05)
    child.send_signal(signal.SIGINT)
    _, stderr = child.communicate(timeout=60)
    assert child.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert f"resume with: dexspec run --resume {run}" in stderr
    log = (run / "train.log").read_text()
    assert "interrupted after iteration" in log and "--resume" in log
    done = len(rows_without_time(run))
    assert 1 <= done < 8
    assert not json.loads((run / "summary.json").read_text())["finished"]
    summary = train(load_spec(SPEC, OVERRIDES), run, make_task, resume=True, quiet=True)
    assert summary["finished"] and summary["iterations"] == 8
