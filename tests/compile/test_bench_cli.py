"""`dexspec bench` end to end on a tiny batch (figures are not asserted: speed belongs in bench/, not in tests)."""

from __future__ import annotations

import json

import pytest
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


def test_bench_engine_warp_reports_both_engines_and_their_ratio_per_world_count():
    from dexspec.schema.semantic import warp_installed

    if not warp_installed():
        pytest.skip("MuJoCo Warp is not installed (pip install 'dexspec[warp]')")
    args = ["bench", str(SPECS / "valve_npg.yaml"), "--engine", "warp", "--worlds", "2,3", "--steps", "2"]
    result = runner.invoke(app, [*args, "--repeats", "1", "--threads", "1", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output[result.output.index("{") : result.output.rindex("}") + 1])
    assert data["device"] == "cpu" and [row["worlds"] for row in data["worlds"]] == [2, 3]
    for row in data["worlds"]:
        assert row["mujoco_steps_per_s"] > 0 and row["warp_steps_per_s"] > 0 and row["warp_warnings"] == 0
        assert row["warp_ratio"] == row["warp_steps_per_s"] / row["mujoco_steps_per_s"]


@pytest.mark.parametrize("bad", [["--worlds", "0"], ["--worlds", "many"], ["--engine", "gpu"], ["--train"]])
def test_bench_engine_usage_errors_are_one_line(bad):
    args = ["bench", str(SPECS / "valve_npg.yaml"), *bad]
    result = runner.invoke(app, args if "--engine" in bad else [*args, "--engine", "warp"])
    assert result.exit_code == 2 and "Traceback" not in result.output
    assert len(result.output.strip().splitlines()) == 1, result.output
