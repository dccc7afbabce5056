"""`dexspec report`: files exist and the data behind each plot is the expected series."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from analysis.conftest import make_sweep
from dexspec.analysis.report import build_report


def _rows(path: Path) -> list[dict]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


@pytest.fixture
def sweep(tmp_path: Path, valve_dump: dict) -> Path:
    r1 = {"reward": {"angle_error": {"term": "object_angle_error", "weight": -1.0, "params": {}}}}
    groups = {"reward=valve": {}, "reward=r1": r1}
    return make_sweep(
        tmp_path / "multirun",
        valve_dump,
        groups,
        [0, 1],
        {"reward=valve": [0.6, 1.0], "reward=r1": [0.2, 0.4]},
        iterations=6,
    )


@pytest.mark.slow
def test_report_writes_plots_csvs_and_markdown(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    report = build_report([sweep], out)
    for stem in ("learning_curves", "success", "reward_terms"):
        assert (out / f"{stem}.png").stat().st_size > 5000
        assert (out / f"{stem}.csv").is_file()
        assert f"({stem}.png)" in report.read_text()
    valve = next(line for line in report.read_text().splitlines() if line.startswith("| reward=valve |"))
    assert valve.split(" | ")[3] == "2/2"  # the trained column (after paper criterion and its steps)


@pytest.mark.slow
def test_learning_curve_series_are_normalized_per_reward(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    build_report([sweep], out)
    rows = _rows(out / "learning_curves.csv")
    assert {r["group"] for r in rows} == {"reward=valve", "reward=r1"}
    by_group = {g: [r for r in rows if r["group"] == g] for g in ("reward=valve", "reward=r1")}
    assert [int(r["iteration"]) for r in by_group["reward=valve"]] == [1, 2, 3, 4, 5, 6]
    # reward=valve: returns ramp from -20 to 100*final; best final return (seed 1: 100) scores 1, random (-20) 0.
    last = by_group["reward=valve"][-1]
    assert float(last["score_max"]) == pytest.approx(1.0)
    assert float(last["score_min"]) == pytest.approx((60 + 20) / 120)
    assert float(last["score_mean"]) == pytest.approx(((60 + 20) / 120 + 1.0) / 2)
    assert int(last["n_runs"]) == 2
    # reward=r1 is normalized on its own best (40), not on the other reward's scale.
    assert float(by_group["reward=r1"][-1]["score_max"]) == pytest.approx(1.0)
    first = by_group["reward=r1"][0]
    assert float(first["return_mean"]) == pytest.approx(-20 + ((20 + 20) / 6 + (40 + 20) / 6) / 2)


@pytest.mark.slow
def test_success_and_reward_term_series(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    build_report([sweep], out)
    rows = _rows(out / "success.csv")
    success = [r for r in rows if r["group"] == "reward=valve" and r["source"] == "eval_success"]
    training = [r for r in rows if r["group"] == "reward=valve" and r["source"] == "success_rate"]
    assert len(success) == len(training) == 6
    assert float(training[0]["success_pct_mean"]) == pytest.approx(100 * (0.6 + 1.0) / 2 / 6)
    assert success[0]["success_pct_mean"] == ""  # iteration 1 not evaluated in either seed
    assert float(success[1]["success_pct_mean"]) == pytest.approx(100 * (0.6 + 1.0) / 2 * 2 / 6)
    assert float(success[-1]["success_pct_max"]) == pytest.approx(100.0)
    terms = _rows(out / "reward_terms.csv")
    assert {r["term"] for r in terms} == {"angle_error", "near_bonus", "close_bonus"}
    assert {r["group"] for r in terms if r["term"] == "near_bonus"} == {"reward=valve"}
    assert {r["group"] for r in terms if r["term"] == "angle_error"} == {"reward=valve", "reward=r1"}


@pytest.mark.slow
def test_training_time_table_median_and_spread(sweep: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    build_report([sweep], out)
    table = {r["group"]: r for r in _rows(out / "training_time.csv")}
    valve = table["reward=valve"]
    assert valve["trained"] == "2" and valve["runs"] == "2"
    assert float(valve["env_steps_to_trained_median"]) == 5 * 6000
    assert float(valve["wall_s_to_trained_max"]) == 10.0
    assert table["reward=r1"]["trained"] == "0" and table["reward=r1"]["env_steps_to_trained_median"] == ""


def test_report_on_a_folder_without_runs_fails_clearly(tmp_path: Path) -> None:
    from dexspec.schema.loader import SpecError

    (tmp_path / "empty").mkdir()
    with pytest.raises(SpecError) as exc:
        build_report([tmp_path / "empty"], tmp_path / "out")
    assert "no run folders" in exc.value.errors[0]


@pytest.mark.slow
def test_each_run_is_zeroed_on_its_own_random_policy(tmp_path: Path, valve_dump: dict) -> None:
    from analysis.fakerun import write_run

    # Same reward, different action modes: random policies differ (-20 vs -60); both reach the best return 40.
    for job, (mode, random) in enumerate((("position", -20.0), ("torque", -60.0))):
        spec = {**valve_dump, "action": {**valve_dump["action"], "mode": mode}}
        run = write_run(tmp_path / "sweep" / str(job), spec, [random, 40.0], [0.0, 1.0], 0, random_return=random)
        (run / ".hydra").mkdir()
        (run / ".hydra" / "overrides.yaml").write_text(f"- action={mode}\n")
    build_report([tmp_path / "sweep"], tmp_path / "out")
    rows = _rows(tmp_path / "out" / "learning_curves.csv")
    scores = {(r["group"], r["iteration"]): float(r["score_mean"]) for r in rows}
    assert scores[("action=position", "1")] == pytest.approx(0.0)
    assert scores[("action=torque", "1")] == pytest.approx(0.0)
    assert scores[("action=torque", "2")] == pytest.approx(1.0)


@pytest.mark.slow
def test_a_stopped_run_ends_at_its_stop_and_chance_is_drawn(tmp_path: Path, valve_dump: dict) -> None:
    import json

    from analysis.fakerun import write_run

    # Seed 0 stopped after 3 iterations at 100% (a lucky stop); seed 1 ran 6 iterations and fell back to 20%.
    curves = {0: [0.0, 0.5, 1.0], 1: [0.0, 0.5, 1.0, 0.6, 0.4, 0.2]}
    for seed, success in curves.items():
        run = write_run(
            tmp_path / "sweep" / str(seed), {**valve_dump, "seed": seed}, [0.0] * len(success), success, seed
        )
        summary = json.loads((run / "summary.json").read_text())
        summary["chance"] = {"random": {"success": 0.08 + 0.02 * seed}, "initial": {"success": 0.1}}
        summary["paper_criterion_at"] = {"iteration": 3, "env_steps": 18000, "wall_s": 6.0, "robot_hours": 0.5}
        (run / "summary.json").write_text(json.dumps(summary))
    build_report([tmp_path / "sweep"], tmp_path / "out")
    rows = [r for r in _rows(tmp_path / "out" / "success.csv") if r["source"] == "success_rate"]
    last = rows[-1]
    # the mean at iteration 6 is over the run still going (20%), not (100% carried forward + 20%) / 2
    assert last["iteration"] == "6" and float(last["success_pct_mean"]) == pytest.approx(20.0)
    assert last["n_runs"] == "1"
    (time_row,) = _rows(tmp_path / "out" / "training_time.csv")
    assert float(time_row["chance_random"]) == pytest.approx(0.09) and time_row["paper_reached"] == "2"
    assert float(time_row["paper_criterion_at_env_steps_median"]) == 18000
    report = (tmp_path / "out" / "report.md").read_text()
    assert "not reached" in report and "0.09 / 0.1" in report
