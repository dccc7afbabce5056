"""Override parsing, sweep expansion and validation before launch (errors name the override)."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import REPO

from dexspec.launch.hydra_app import expand_jobs, hydra_overrides, validate_jobs
from dexspec.schema.loader import SpecError

VALVE = REPO / "specs" / "valve_npg.yaml"


def test_sweep_expands_to_the_cartesian_product_in_hydra_order() -> None:
    jobs = expand_jobs(["reward=r1,r2,r3", "seed=0,1", "algorithm.iterations=3"], multirun=True)
    assert len(jobs) == 6
    assert jobs[0] == ["reward=r1", "seed=0", "algorithm.iterations=3"]
    assert jobs[1] == ["reward=r1", "seed=1", "algorithm.iterations=3"]
    assert jobs[-1] == ["reward=r3", "seed=1", "algorithm.iterations=3"]


def test_hydra_overrides_do_not_reach_the_spec() -> None:
    jobs = expand_jobs(["hydra/launcher=joblib", "hydra.launcher.n_jobs=3", "reward=r1,r2"], multirun=True)
    assert jobs == [["reward=r1"], ["reward=r2"]]


def test_sweep_without_multirun_is_an_error_naming_it() -> None:
    with pytest.raises(SpecError) as exc:
        expand_jobs(["reward=r1,r2"], multirun=False)
    assert "reward=r1,r2" in exc.value.errors[0] and "-m" in exc.value.errors[0]


def test_unparsable_override_is_named() -> None:
    with pytest.raises(SpecError) as exc:
        expand_jobs(["algorithm.step_size=[0.1"], multirun=False)
    assert "algorithm.step_size=[0.1" in exc.value.errors[0]


def test_config_group_and_append_overrides_compose_into_the_spec() -> None:
    (spec,) = validate_jobs(VALVE, [["reward=r3", "algorithm.step_size=0.05", "+randomization.friction=[0.8,1.2]"]])
    assert list(spec.reward) == ["angle_error", "near_bonus", "close_bonus", "velocity_cost"]
    assert spec.algorithm.step_size == 0.05
    assert (spec.randomization.friction.low, spec.randomization.friction.high) == (0.8, 1.2)


@pytest.mark.parametrize("bad", ["reward=r9", "algorithm.stepsize=0.1", "algorithm.step_size=abc"])
def test_bad_override_fails_validation_naming_it(bad: str) -> None:
    with pytest.raises(SpecError) as exc:
        validate_jobs(VALVE, [[bad]])
    text = "\n".join(exc.value.errors)
    assert bad.split("=")[0] in text


def test_every_job_of_a_sweep_is_validated_and_the_bad_one_named() -> None:
    jobs = expand_jobs(["algorithm.step_size=0.05,-1"], multirun=True)
    with pytest.raises(SpecError) as exc:
        validate_jobs(VALVE, jobs)
    assert len(exc.value.errors) == 1
    assert exc.value.errors[0].startswith("override 'algorithm.step_size=-1'")
    assert exc.value.errors[0].endswith("[sweep job 1: algorithm.step_size=-1]")


def test_user_hydra_settings_win_over_ours() -> None:
    args = hydra_overrides(["hydra.run.dir=elsewhere", "reward=r1"], "valve_npg")
    assert "hydra.run.dir=elsewhere" in args
    assert not any(a.startswith("hydra.run.dir=outputs") for a in args)
    assert "hydra.job.chdir=false" in args and args[-1] == "reward=r1"


def test_missing_spec_file(tmp_path: Path) -> None:
    from dexspec.launch.hydra_app import launch

    with pytest.raises(SpecError):
        launch(tmp_path / "nope.yaml", [], multirun=False)


def test_a_problem_shared_by_every_job_is_reported_once() -> None:
    jobs = expand_jobs(["reward=r9", "seed=0,1,2"], multirun=True)
    with pytest.raises(SpecError) as exc:
        validate_jobs(VALVE, jobs)
    (line,) = exc.value.errors
    assert line.startswith("override 'reward=r9'") and line.endswith("[all 3 sweep jobs]")
