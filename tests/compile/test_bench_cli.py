"""`dexspec bench` end to end on a tiny batch (figures are not asserted: speed belongs in bench/, not in tests)."""

from __future__ import annotations

import json

from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app

runner = CliRunner()


def test_bench_json_reports_every_path_and_ratio():
    result = runner.invoke(
        app, ["bench", str(SPECS / "valve_npg.yaml"), "--envs", "4", "--steps", "3", "--repeats", "1", "--json"]
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.output[result.output.index("{") :])
    assert data["envs"] == 4 and data["frame_skip"] * data["timestep"] == 0.1
    for key in ("rollout_steps_per_s", "random_steps_per_s", "policy_steps_per_s", "reset_ms"):
        assert data[key] > 0
    assert data["policy_ratio"] == data["policy_steps_per_s"] / data["rollout_steps_per_s"]


def test_bench_of_a_missing_spec_is_a_usage_error():
    result = runner.invoke(app, ["bench", "no/such/spec.yaml"])
    assert result.exit_code == 2
    assert "Traceback" not in result.output


def test_bench_train_json_splits_the_iteration_time_and_reports_the_ratio():
    result = runner.invoke(
        app,
        [
            "bench",
            str(SPECS / "valve_npg.yaml"),
            "algorithm.trajectories_per_iter=6",
            "algorithm.horizon=5",
            "evaluation.rollouts=2",
            "--train",
            "--iterations",
            "2",
            "--repeats",
            "1",
            "--threads",
            "1",
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.output[result.output.index("{") : result.output.rindex("}") + 1])
    assert data["iterations"] == 2 and data["env_steps"] == 2 * 6 * 5 and data["threads"] == 1
    for phase in ("physics", "policy_inference", "advantage_gae", "npg_update", "baseline_fit", "evaluation"):
        assert data["phases_s"][phase] > 0, phase
    assert {"logging_mcap", "checkpoint", "metrics_summary", "other"} <= set(data["phases_s"])
    assert sum(data["phases_s"].values()) <= data["loop_s"] * 1.001 and data["startup_s"] > 0
    assert data["train_ratio"] == data["train_env_steps_per_s"] / data["rollout_steps_per_s"]
