"""Diff of run folders and sweeps: bootstrap CIs over seeds on known numbers, differences and how sure they are."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from analysis.conftest import make_sweep
from dexspec.analysis.diff import diff, render
from dexspec.analysis.stats import bootstrap_ci, compare, estimate


def _exact_bootstrap_quantiles(values: list[float]) -> tuple[float, float]:
    """All n^n equally likely resamples enumerated: the distribution the bootstrap samples from."""
    means = sorted(np.mean(c) for c in itertools.product(values, repeat=len(values)))
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def test_bootstrap_ci_matches_the_exact_resampling_distribution() -> None:
    values = [0.2, 0.5, 0.9, 1.0]
    low, high = bootstrap_ci(values)
    exact_low, exact_high = _exact_bootstrap_quantiles(values)
    assert abs(low - exact_low) < 0.03 and abs(high - exact_high) < 0.03
    assert bootstrap_ci(values) == (low, high)  # fixed seed: same interval every time


def test_estimate_edge_cases() -> None:
    assert estimate([3.0, 3.0, 3.0]).low == 3.0 and estimate([3.0, 3.0, 3.0]).high == 3.0
    single = estimate([0.7, None])
    assert (single.mean, single.low, single.n) == (0.7, None, 1)
    assert estimate([None, float("nan")]).n == 0
    # non-overlapping intervals over 3 seeds are no evidence: an exact permutation test cannot go below p = 0.1
    far = compare([0.0, 0.1, 0.2], [0.9, 1.0, 1.0])
    assert far.p_value == 0.1 and far.verdict.startswith("not distinguishable at 3 vs 3 seeds")
    assert far.low > 0  # the interval on the difference is still reported
    six = compare([0.0, 0.1, 0.2, 0.05, 0.15, 0.1], [0.9, 1.0, 1.0, 0.95, 0.9, 1.0])
    assert six.p_value < 0.01 and six.verdict.startswith("B higher")
    assert compare([0.7], [0.1, 0.2]).verdict.startswith("n/a")


def test_diff_of_two_sweeps_over_seeds(tmp_path: Path, valve_dump: dict) -> None:
    finals_a, finals_b = [0.2, 0.3, 0.4], [0.8, 0.9, 1.0]
    a = make_sweep(
        tmp_path / "a", valve_dump, {"algorithm.step_size=0.1": {}}, [0, 1, 2], {"algorithm.step_size=0.1": finals_a}
    )
    b_spec = {**valve_dump, "algorithm": {**valve_dump["algorithm"], "step_size": 0.2}}
    b = make_sweep(
        tmp_path / "b", b_spec, {"algorithm.step_size=0.2": {}}, [0, 1, 2], {"algorithm.step_size=0.2": finals_b}
    )
    result = diff(str(a), str(b))
    assert [(c["path"], c["old"], c["new"]) for c in result["spec_changes"]] == [("algorithm.step_size", 0.1, 0.2)]
    assert result["varies_within"]["a"] == {"seed": [0, 1, 2]}
    rows = {r["metric"]: r for r in result["results"]}
    success = rows["success_rate"]
    assert success["a"]["n"] == 3 and abs(success["a"]["mean"] - 0.3) < 1e-12
    assert abs(success["difference"] - 0.6) < 1e-12
    assert (success["a"]["low"], success["a"]["high"]) == bootstrap_ci(finals_a)
    assert abs(success["comparison"]["difference"] - 0.6) < 1e-12 and success["comparison"]["low"] > 0
    assert success["comparison"]["verdict"] == "not distinguishable at 3 vs 3 seeds (p=0.1)"
    # env steps to trained only over trained runs: none of A (all < 0.5), all of B.
    assert rows["env_steps_to_trained"]["a"]["n"] == 0 and rows["env_steps_to_trained"]["b"]["n"] == 3
    assert rows["final_return"]["b"]["mean"] == 90.0
    assert "reward.close_bonus" in rows
    text = render(result, "text")
    assert "algorithm.step_size: 0.1 -> 0.2" in text and "success_rate" in text
    assert "not distinguishable at 3 vs 3 seeds" in text
    assert "trained: A 0/3, B 3/3" in text


def test_diff_of_single_run_folders(tmp_path: Path, valve_dump: dict) -> None:
    sweep = make_sweep(tmp_path / "s", valve_dump, {"reward=valve": {}}, [0, 1], {"reward=valve": [0.5, 0.7]})
    result = diff(str(sweep / "0"), str(sweep / "1"))
    assert [c["path"] for c in result["spec_changes"]] == ["seed"]
    success = {r["metric"]: r for r in result["results"]}["success_rate"]
    assert success["a"]["n"] == 1 and success["comparison"]["verdict"].startswith("n/a")
    assert abs(success["difference"] - 0.2) < 1e-12


def test_where_selects_groups_of_one_sweep(tmp_path: Path, valve_dump: dict) -> None:
    r1 = {"reward": {"angle_error": {"term": "object_angle_error", "weight": -1.0, "params": {}}}}
    sweep = make_sweep(
        tmp_path / "s",
        valve_dump,
        {"reward=valve": {}, "reward=r1": r1},
        [0, 1, 2],
        {"reward=valve": [0.6, 0.7, 0.8], "reward=r1": [0.1, 0.2, 0.3]},
    )
    result = diff(str(sweep), str(sweep), where_a=("reward=r1",), where_b=("reward=valve",))
    assert result["a"]["runs"] == 3 and result["b"]["runs"] == 3
    assert {c["path"] for c in result["spec_changes"]} == {"reward.near_bonus", "reward.close_bonus"}
    success = {r["metric"]: r for r in result["results"]}["success_rate"]
    assert abs(success["a"]["mean"] - 0.2) < 1e-12 and abs(success["difference"] - 0.5) < 1e-12


def test_a_folder_of_links_pools_one_group_from_several_sweeps(tmp_path: Path, valve_dump: dict) -> None:
    first = make_sweep(tmp_path / "s1", valve_dump, {"reward=valve": {}}, [0], {"reward=valve": [0.2]})
    second = make_sweep(tmp_path / "s2", valve_dump, {"reward=valve": {}}, [1, 2], {"reward=valve": [0.4, 0.6]})
    pool = tmp_path / "pool"
    pool.mkdir()
    (pool / "a").symlink_to(first)
    (pool / "b").symlink_to(second)
    (pool / "loop").symlink_to(pool)  # must not recurse forever
    result = diff(str(pool), str(first / "0"))
    assert result["a"]["runs"] == 3
    assert result["varies_within"]["a"] == {"seed": [0, 1, 2]}


def test_diff_shows_a_changed_code_version_or_demo_file(tmp_path: Path, valve_dump: dict) -> None:
    import json

    sweep = make_sweep(tmp_path / "s", valve_dump, {"reward=valve": {}}, [0, 1], {"reward=valve": [0.5, 0.7]})
    for job, (commit, sha) in enumerate([("a" * 40, "1" * 64), ("b" * 40, "2" * 64)]):
        path = sweep / str(job) / "summary.json"
        summary = json.loads(path.read_text())
        summary["code_version"] = {"version": "0.1.0", "git_commit": commit, "git_dirty": job == 1}
        summary["demo_files"] = {"specs/demos/valve_20.mcap": sha}
        path.write_text(json.dumps(summary))
    result = diff(str(sweep / "0"), str(sweep / "1"))
    changes = {c["path"]: (c["old"], c["new"]) for c in result["provenance_changes"]}
    assert changes == {
        "code": ("a" * 12, "b" * 12 + " (dirty)"),
        "demo specs/demos/valve_20.mcap": ("1" * 12, "2" * 12),
    }
    assert f"code: {'a' * 12} -> {'b' * 12} (dirty)" in render(result, "text")
