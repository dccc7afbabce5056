"""The Optuna search's objective and search space without training: a trial's value is the median (or mean) of its
seeds' summary.json metric, a seed that never trained counting as the whole budget; the searched overrides become
dimensions whose every bound and choice is validated before the first trial."""

from __future__ import annotations

import pytest
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.launch.hydra_app import expand_jobs
from dexspec.launch.search_space import aggregate, budget, check_settings, probe_jobs, seed_value, split_search
from dexspec.schema.loader import SpecError, load_spec
from dexspec.schema.overrides import parse_overrides

TINY = ["algorithm.iterations=2", "algorithm.trajectories_per_iter=12", "algorithm.horizon=12"]


@pytest.fixture(scope="module")
def spec():
    return load_spec(SPECS / "valve_npg.yaml", TINY)


def test_a_seed_never_trained_counts_the_budget_of_env_steps(spec) -> None:
    assert budget(spec, "env_steps_to_trained") == 2 * 12 * 12
    never = {"env_steps_to_trained": None, "trained": False, "wall_s": 3.5}
    assert seed_value(never, spec, "env_steps_to_trained") == 288.0
    assert seed_value({"env_steps_to_trained": 144}, spec, "env_steps_to_trained") == 144.0
    assert seed_value({"iteration_trained": None}, spec, "iteration_trained") == 2.0
    assert seed_value(never, spec, "wall_s_to_trained") == 3.5  # the time it spent without training


def test_the_objective_is_the_median_or_the_mean_of_the_seeds(spec) -> None:
    values = [seed_value({"env_steps_to_trained": v}, spec, "env_steps_to_trained") for v in (48, None, 96)]
    assert values == [48.0, 288.0, 96.0]
    assert aggregate(values, "median") == 96.0  # one seed that never trained does not drag the trial
    assert aggregate(values, "mean") == pytest.approx(144.0)
    assert aggregate([288.0, 144.0], "median") == 216.0  # k=2: the median is the mean of the two


def test_a_metric_that_is_not_a_number_is_one_line_naming_the_field(spec) -> None:
    with pytest.raises(ValueError, match=r"summary.json final_return: expected a number, found None"):
        seed_value({"final_return": None}, spec, "final_return")
    with pytest.raises(ValueError, match="expected a number, found True"):
        seed_value({"final_eval_success": True}, spec, "final_eval_success")
    with pytest.raises(SpecError) as caught:
        check_settings("return", "max", 0, "down")
    text = " ".join(str(p) for p in caught.value.items)
    assert "hydra.sweeper.metric=return" in text and "hydra.sweeper.aggregate=max" in text
    assert "hydra.sweeper.seeds=0" in text and "hydra.sweeper.direction=down" in text


def test_searched_overrides_become_dimensions_and_probe_jobs() -> None:
    parsed = [
        o.parsed
        for o in parse_overrides(
            [
                "algorithm.iterations=2",
                "++algorithm.step_size=interval(0.01,0.2)",
                "algorithm.cg_iters=int(interval(5,20))",
                "algorithm.gamma=tag(log,interval(0.9,0.999))",
                "seed=choice(0,1,2)",
            ]
        )
    ]
    fixed, dims = split_search(parsed)
    assert fixed == ["algorithm.iterations=2"]
    assert [(d.name, d.kind, d.log) for d in dims] == [
        ("algorithm.step_size", "float", False),
        ("algorithm.cg_iters", "int", False),
        ("algorithm.gamma", "float", True),
        ("seed", "categorical", False),
    ]
    jobs = probe_jobs(fixed, dims)
    assert jobs[0] == [
        "algorithm.iterations=2",
        "++algorithm.step_size=0.01",
        "algorithm.cg_iters=5",
        "algorithm.gamma=0.9",
        "seed=0",
    ]
    assert [j[-1] for j in jobs] == ["seed=0", "seed=1", "seed=2"]  # every choice composed once
    assert jobs[1][1:4] == ["++algorithm.step_size=0.2", "algorithm.cg_iters=20", "algorithm.gamma=0.999"]


def test_a_grid_sweep_still_expands_to_the_cartesian_product() -> None:
    jobs = expand_jobs(["seed=0,1", "algorithm.step_size=0.05,0.1", "algorithm.iterations=2"], multirun=True)
    assert jobs == [
        ["seed=0", "algorithm.step_size=0.05", "algorithm.iterations=2"],
        ["seed=0", "algorithm.step_size=0.1", "algorithm.iterations=2"],
        ["seed=1", "algorithm.step_size=0.05", "algorithm.iterations=2"],
        ["seed=1", "algorithm.step_size=0.1", "algorithm.iterations=2"],
    ]


def test_a_bad_bound_of_a_search_fails_before_any_folder(tmp_path) -> None:
    sweep = tmp_path / "sweep"
    args = ["run", str(SPECS / "valve_npg.yaml"), "-m", "hydra/sweeper=optuna", *TINY]
    refused = CliRunner().invoke(app, [*args, "algorithm.step_size=interval(-1,0.2)", f"hydra.sweep.dir={sweep}"])
    assert refused.exit_code == 1, refused.output
    assert "algorithm.step_size" in refused.output and "Traceback" not in refused.output
    searched = [*args, "algorithm.step_size=interval(0.01,0.2)", f"hydra.sweep.dir={sweep}"]
    bad_metric = CliRunner().invoke(app, [*searched, "hydra.sweeper.metric=return"])
    assert bad_metric.exit_code == 1 and "override 'hydra.sweeper.metric=return': expected one of" in bad_metric.output
    nothing = CliRunner().invoke(app, [*args, f"hydra.sweep.dir={sweep}"])
    assert nothing.exit_code == 1 and "needs a searched field" in nothing.output
    assert not sweep.exists() or not any(sweep.iterdir())


def test_a_seed_of_a_trial_is_resumed_through_its_sweep(tmp_path) -> None:
    from dexspec.runtime.run_start import resume_command

    seed = tmp_path / "sweep" / "3" / "seed-1"
    seed.mkdir(parents=True)
    assert resume_command(seed) == f"dexspec run --resume {seed}"
    (tmp_path / "sweep" / "sweep.json").write_text("{}")
    assert resume_command(seed) == f"dexspec run --resume {tmp_path / 'sweep'}"  # the study, not the lone seed


def test_a_study_storage_that_is_not_a_database_is_one_line(tmp_path) -> None:
    garbage = tmp_path / "not.db"
    garbage.write_bytes(b"this is not sqlite" * 100)
    args = ["run", str(SPECS / "valve_npg.yaml"), "-m", "hydra/sweeper=optuna", *TINY]
    args += ["algorithm.step_size=interval(0.01,0.2)", f"hydra.sweeper.storage=sqlite:///{garbage}"]
    refused = CliRunner().invoke(app, [*args, f"hydra.sweep.dir={tmp_path / 'sweep'}"])
    assert refused.exit_code == 1, refused.output
    assert "cannot open the Optuna study" in refused.output and "Traceback" not in refused.output
    assert len(refused.output.strip().splitlines()) == 1
