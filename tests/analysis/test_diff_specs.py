"""Spec diff: dotted paths after resolving defaults; no false changes for cosmetics."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from conftest import REPO

from dexspec.analysis.diff import diff, diff_specs, render
from dexspec.schema.loader import SpecError, load_spec


def _dump(path: Path, overrides: list[str] | None = None) -> dict:
    return load_spec(path, overrides or []).model_dump(mode="json")


def _changes(a: Path, b: Path) -> dict[str, tuple]:
    return {c["path"]: (c["old"], c["new"]) for c in diff(str(a), str(b))["spec_changes"]}


def test_identical_spec_has_no_changes(valve_dump: dict) -> None:
    assert diff_specs(valve_dump, valve_dump) == []


def test_nested_and_list_changes_are_dotted_paths() -> None:
    a = _dump(REPO / "specs" / "valve_npg.yaml")
    b = _dump(
        REPO / "specs" / "valve_npg.yaml",
        [
            "algorithm.policy.hidden_sizes=[128,128]",
            "algorithm.gamma=0.99",
            "observation.terms=[joint_angles,object_angle]",
        ],
    )
    changes = {c.path: (c.old, c.new) for c in diff_specs(a, b)}
    assert changes == {
        "algorithm.policy.hidden_sizes": ([64, 64], [128, 128]),
        "algorithm.gamma": (0.995, 0.99),
        "observation.terms": (
            ["joint_angles", "object_angle", "goal_distance", "last_action"],
            ["joint_angles", "object_angle"],
        ),
    }


def test_added_reward_term_is_one_change_and_group_swap_shows_weights() -> None:
    a = _dump(REPO / "specs" / "valve_npg.yaml", ["reward=r2"])
    b = _dump(REPO / "specs" / "valve_npg.yaml", ["reward=r3"])
    (change,) = diff_specs(a, b)
    assert change.path == "reward.velocity_cost"
    assert change.new == {"term": "joint_velocity_norm", "weight": -1.0}
    back = diff_specs(b, a)
    assert back[0].path == "reward.velocity_cost" and back[0].new.__class__.__name__ == "_Unset"


@pytest.mark.slow
def test_defaults_resolved_reordered_keys_units_and_comments_are_not_changes(spec_dir: Path) -> None:
    original = spec_dir / "valve_npg.yaml"
    text = original.read_text()
    # Same experiment written differently: keys reordered, 180deg as radians, 10Hz as a number, comments
    # removed, and a field the original leaves to its default spelled out (evaluation.stop_when_trained: true).
    variant = spec_dir / "valve_variant.yaml"
    body = text.replace("goal:\n  angle: 180deg\n", "").replace("control_rate: 10Hz", "control_rate: 10")
    body = "\n".join(line.split(" #")[0].rstrip() for line in body.splitlines() if not line.startswith("#"))
    body = body.replace("name: valve_npg", "name: valve_variant\ngoal: {angle: 3.14159rad}")
    body += (
        "\nevaluation:\n  patience: 0\n  deterministic: true\n  every: 1\n  rollouts: 10\n  stop_when_trained: true\n"
    )
    body = body.replace("evaluation:\n  rollouts: 10\n  every: 1\n  deterministic: true\n  patience: 0\n", "", 1)
    variant.write_text(body)
    assert _dump(variant)["name"] == "valve_variant"
    assert _changes(original, variant) == {}
    assert "name" in {c["path"] for c in diff(str(original), str(variant), include_meta=True)["spec_changes"]}


def test_real_change_in_group_file_is_found(spec_dir: Path) -> None:
    (spec_dir / "reward" / "valve.yaml").write_text(
        (spec_dir / "reward" / "valve.yaml").read_text().replace("weight: 50.0", "weight: 25.0")
    )
    assert _changes(REPO / "specs" / "valve_npg.yaml", spec_dir / "valve_npg.yaml") == {
        "reward.close_bonus.weight": (50.0, 25.0)
    }


def _git(repo: Path, *args: str) -> None:
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True)


@pytest.mark.slow
def test_spec_at_git_revision_reads_the_committed_folder(spec_dir: Path) -> None:
    repo = spec_dir.parent
    _git(repo, "init", "-q")
    _git(repo, "-c", "user.email=t@t", "-c", "user.name=t", "add", "specs")
    _git(repo, "-c", "user.email=t@t", "-c", "user.name=t", "commit", "-q", "-m", "base")
    group = spec_dir / "reward" / "valve.yaml"  # the change is in a defaults file, not the spec itself
    group.write_text(group.read_text().replace("weight: 10.0", "weight: 5.0"))
    spec = spec_dir / "valve_npg.yaml"
    spec.write_text(spec.read_text().replace("step_size: 0.1", "step_size: 0.2"))
    result = diff(f"{spec}@HEAD", str(spec))
    assert {c["path"]: (c["old"], c["new"]) for c in result["spec_changes"]} == {
        "algorithm.step_size": (0.1, 0.2),
        "reward.near_bonus.weight": (10.0, 5.0),
    }
    assert "algorithm.step_size: 0.1 -> 0.2" in render(result, "text")
    with pytest.raises(SpecError) as exc:
        diff(f"{spec}@nosuchrev", str(spec))
    assert "nosuchrev" in exc.value.errors[0]


def test_markdown_and_json_formats(valve_dump: dict) -> None:
    result = diff(str(REPO / "specs" / "valve_npg.yaml"), str(REPO / "specs" / "box_npg.yaml"))
    assert "object.type" in {c["path"] for c in result["spec_changes"]}
    md = render(result, "md")
    assert "| `object.type` | valve | box |" in md
    import json

    assert json.loads(render(result, "json"))["spec_changes"] == result["spec_changes"]


def _two_commits(spec_dir: Path) -> Path:
    """specs/ committed twice (step_size 0.1, then 0.2); the working tree has 0.3."""
    repo = spec_dir.parent
    user = ("-c", "user.email=t@t", "-c", "user.name=t")
    _git(repo, "init", "-q")
    _git(repo, *user, "add", "specs")
    _git(repo, *user, "commit", "-q", "-m", "base")
    spec = spec_dir / "valve_npg.yaml"
    spec.write_text(spec.read_text().replace("step_size: 0.1", "step_size: 0.2"))
    _git(repo, *user, "commit", "-q", "-am", "second")
    spec.write_text(spec.read_text().replace("step_size: 0.2", "step_size: 0.3"))
    return spec


def test_revision_with_an_at_sign_is_split_after_the_spec(spec_dir: Path) -> None:
    spec = _two_commits(spec_dir)
    changes = diff(f"{spec}@HEAD@{{1}}", str(spec))["spec_changes"]  # the reflog: the commit before HEAD
    assert {c["path"]: (c["old"], c["new"]) for c in changes} == {"algorithm.step_size": (0.1, 0.3)}


@pytest.mark.parametrize("rev", ["-z", "--full-tree", "--output=x"])
def test_a_revision_is_never_passed_to_git_as_an_option(spec_dir: Path, rev: str) -> None:
    spec = _two_commits(spec_dir)
    with pytest.raises(SpecError) as exc:
        diff(f"{spec}@{rev}", str(spec))
    (error,) = exc.value.errors
    assert f"'{rev}' is not a git revision; expected e.g. HEAD" in error
    assert not (spec_dir.parent / "x").exists()
