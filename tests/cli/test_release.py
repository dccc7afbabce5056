"""What an installed dexspec offers besides the clone: shipped specs by name, --version, shell completion, one
gymnasium id per shipped spec with its episode length, and render() refusing without a render mode.

The wheel itself (built, installed in a fresh venv outside the repository, validating and training a shipped spec)
is tests/test_wheel.py (slow)."""

from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
from conftest import REPO, SPECS
from typer.testing import CliRunner

import dexspec
from dexspec.cli import app
from dexspec.schema import shipped

runner = CliRunner()
DEXSPEC = str(Path(sys.executable).parent / "dexspec")  # the console script of this venv, as a user runs it


def test_version_is_the_packages_and_pyprojects():
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output.strip() == f"dexspec {dexspec.__version__}"
    pyproject = (REPO / "pyproject.toml").read_text()  # one source of truth: dexspec.__version__
    assert 'dynamic = ["version"]' in pyproject and 'version = { attr = "dexspec.__version__" }' in pyproject
    assert importlib.metadata.version("dexspec") == dexspec.__version__


def test_shell_completion_is_offered_and_completes_commands():
    assert "--install-completion" in runner.invoke(app, ["--help"]).output
    # --show-completion is a flag (the "bash" after it is only there to be a command): the shell comes from
    # shellingham's look at the parent processes, which finds none under nohup or a CI runner's init; typer's
    # switch below makes it read $SHELL instead.
    shell_env = {**os.environ, "_TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION": "1", "SHELL": "/bin/bash"}
    shown = subprocess.run(
        [DEXSPEC, "--show-completion", "bash"], capture_output=True, text=True, timeout=60, env=shell_env
    )
    assert shown.returncode == 0 and "_DEXSPEC_COMPLETE" in shown.stdout, shown.stderr
    env = {"_DEXSPEC_COMPLETE": "complete_bash", "COMP_WORDS": "dexspec spe", "COMP_CWORD": "1"}
    completed = subprocess.run([DEXSPEC], capture_output=True, text=True, timeout=60, env={**os.environ, **env})
    assert "specs" in completed.stdout.split(), (completed.stdout, completed.stderr)


def test_specs_list_names_every_top_level_spec_of_the_clone():
    result = runner.invoke(app, ["specs", "list"])
    assert result.exit_code == 0
    assert result.output.split() == sorted(p.stem for p in SPECS.glob("*.yaml"))
    assert shipped.specs_dir() == SPECS  # a clone (editable install): the repository's own specs/


def test_specs_copy_writes_the_whole_tree_and_the_copy_validates(tmp_path: Path):
    out = tmp_path / "mine"
    result = runner.invoke(app, ["specs", "copy", str(out)])
    assert result.exit_code == 0, result.output
    copied = {p.relative_to(out) for p in out.rglob("*") if p.is_file()}
    assert copied == {p.relative_to(SPECS) for p in SPECS.rglob("*") if p.is_file()}
    checked = runner.invoke(app, ["validate", "--strict", str(out / "valve_dapg.yaml"), "reward=r2"])
    assert checked.exit_code == 0, checked.output  # groups and the demo file resolve inside the copy
    again = runner.invoke(app, ["specs", "copy", str(out)])
    assert again.exit_code == 2 and "not an empty folder" in again.output


def test_a_shipped_spec_is_named_without_its_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.chdir(tmp_path)  # no specs/ here
    for name in ("valve_npg", "valve_dapg.yaml"):
        result = runner.invoke(app, ["validate", name, "reward=r1"])
        assert result.exit_code == 0 and str(SPECS / Path(name).stem) in result.output, result.output
    shown = runner.invoke(app, ["show", "door_npg", "--json"])
    assert shown.exit_code == 0 and '"name": "door_npg"' in shown.output
    missing = runner.invoke(app, ["validate", "valve_nope"])
    assert missing.exit_code == 2 and "no such spec file" in missing.output
    (tmp_path / "valve_npg").write_text("not a spec")  # a file of that name in the cwd wins over the shipped one
    assert runner.invoke(app, ["validate", "valve_npg"]).exit_code != 0


def test_each_shipped_spec_has_a_gymnasium_id_with_its_horizon():
    import dexspec.compile

    ids = {k for k in gym.registry if k.startswith("dexspec/") and k != dexspec.compile.ENV_ID}
    assert ids == {dexspec.compile.shipped_env_id(n) for n in shipped.spec_names()}
    env = gym.make("dexspec/door_npg-v0")
    assert env.spec is not None and env.spec.max_episode_steps == 50 == env.unwrapped.horizon
    assert env.unwrapped.spec_.name == "door_npg"
    short = gym.make("dexspec/valve_npg-v0", overrides=["algorithm.horizon=7"])
    assert short.spec is not None and short.spec.max_episode_steps == 7
    short.reset(seed=0)
    steps = 0
    while True:
        steps += 1
        *_, terminated, truncated, _ = short.step(short.action_space.sample())
        if terminated or truncated:
            break
    assert steps == 7
    with pytest.raises(gym.error.Error, match="render_mode='rgb_array'"):
        short.unwrapped.render()
    vec = gym.make_vec("dexspec/valve_npg-v0", num_envs=2, overrides=["algorithm.horizon=5"])
    assert vec.num_envs == 2 and vec.unwrapped.horizon == 5
