"""`dexspec demos generate|show` and `dexspec eval` as a user runs them."""

from __future__ import annotations

import csv
import json

import numpy as np
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.demos.format import read_demos
from dexspec.launch.tasks import make_task
from dexspec.runtime.trainer import train
from dexspec.schema.loader import load_spec


def test_shipped_demo_files_match_their_specs():
    for spec_name, demo in (("valve_dapg", "valve_20"), ("valve_dapg_wide", "valve_wide_20"), ("box_dapg", "box_20")):
        result = CliRunner().invoke(app, ["demos", "show", str(SPECS / "demos" / f"{demo}.mcap"), "--json"])
        assert result.exit_code == 0, result.output
        info = json.loads(result.stdout)
        assert info["episodes"] == 20 and info["success"] == 20
        assert info["spec_name"] == spec_name and info["action_size"] == 9


def test_generate_writes_successful_demos_from_the_spec_initial_states(tmp_path):
    out = tmp_path / "wide.mcap"
    result = CliRunner().invoke(
        app,
        ["demos", "generate", str(SPECS / "valve_dapg_wide.yaml"), "--n", "4", "--horizon", "60", "--out", str(out)],
    )
    assert result.exit_code == 0, result.output
    meta, episodes = read_demos(out)
    assert meta["observation_size"] == 20 and len(episodes) == 4
    assert all(len(e.actions) == 60 for e in episodes) and "60 steps a demo, execution noise 0.1" in meta["source"]
    starts = [e.observations[0, 9] for e in episodes]  # object_angle follows the 9 joint angles
    assert all(-0.79 <= a <= 0.79 for a in starts) and len({round(a, 6) for a in starts}) == 4
    assert all(e.success for e in episodes)


def test_eval_sweeps_noise_and_rejects_a_bad_sweep(tmp_path):
    spec = load_spec(
        SPECS / "valve_npg.yaml",
        ["algorithm.iterations=1", "algorithm.trajectories_per_iter=4", "algorithm.horizon=6", "evaluation.rollouts=2"],
    )
    run = tmp_path / "run"
    train(spec, run, make_task, quiet=True)
    result = CliRunner().invoke(
        app, ["eval", str(run), "--rollouts", "3", "--sweep", "noise=0:0.2:3", "--sweep", "init_angle=-10deg,10deg"]
    )
    assert result.exit_code == 0, result.output
    with open(run / "eval" / "robustness.csv") as f:
        rows = list(csv.DictReader(f))
    # each condition with the deterministic and the stochastic policy, rates with Wilson intervals
    assert [(r["sweep"], float(r["value"]), r["mode"]) for r in rows] == [
        (sweep, value, mode)
        for sweep, value in [
            ("noise", 0.0),
            ("noise", 0.1),
            ("noise", 0.2),
            ("init_angle", -0.174533),
            ("init_angle", 0.174533),
        ]
        for mode in ("deterministic", "stochastic")
    ]
    for r in rows:
        assert r["rollouts"] == "3"
        assert 0.0 <= float(r["success_low"]) <= float(r["success_rate"]) <= float(r["success_high"]) <= 1.0
        assert float(r["success_high"]) - float(r["success_low"]) > 0.3  # 3 rollouts say little, and it shows
    assert "success [95% CI]" in result.output
    bad = CliRunner().invoke(app, ["eval", str(run), "--sweep", "friction=0:1:2"])
    assert bad.exit_code == 2 and "unknown sweep 'friction'" in bad.stderr
    missing = CliRunner().invoke(app, ["eval", str(tmp_path / "nothing")])
    assert missing.exit_code == 1 and "not a run folder" in missing.stderr


def test_eval_init_angle_sweep_gives_every_rollout_its_own_start(tmp_path, monkeypatch):
    from dexspec.runtime import evaluate

    spec = load_spec(
        SPECS / "valve_npg.yaml",
        ["algorithm.iterations=1", "algorithm.trajectories_per_iter=4", "algorithm.horizon=4", "evaluation.rollouts=2"],
    )
    run = tmp_path / "run"
    train(spec, run, make_task, quiet=True)
    seen: list[np.ndarray] = []
    real = evaluate.run_confirmation

    def spy(*args, **kwargs):
        seen.append(np.asarray(kwargs["init_angle"]))
        return real(*args, **kwargs)

    monkeypatch.setattr(evaluate, "run_confirmation", spy)
    evaluate.evaluate_run(run, make_task, 6, [evaluate.parse_sweep("init_angle=20deg")], modes=("deterministic",))
    (starts,) = seen
    assert len(set(np.round(starts, 9))) == 6  # six distinct starts ...
    assert np.all(np.abs(starts - np.radians(20)) <= np.radians(3) + 1e-12)  # ... within the spec's +-3 deg spread
