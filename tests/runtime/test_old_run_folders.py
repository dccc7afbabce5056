"""Run folders written before spec formats had versions still load, evaluate and diff (issue #20's acceptance).

data/run_before_run_state/ (commit 8c8613e, see test_run_state.py) holds an unversioned spec.yaml: format 1. It is
read through the one reader of a run's spec (`read_run_spec`), migrated, and hashes to the ``spec_sha256`` its
checkpoint recorded; a run folder of a format newer than this dexspec is refused in one line naming its file.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.runtime.evaluate import evaluate_run, open_run
from dexspec.runtime.run_folder import RunFolder, RunFolderError, sha256_text, spec_to_yaml
from dexspec.schema.migrate import FORMAT_VERSION
from dexspec.schema.run_spec import RunSpecError, read_run_spec, run_spec_text
from runtime.test_run_state import OLD_RUN, six_iterations
from runtime.toy_task import PointReachTask


@pytest.fixture
def old_run(tmp_path: Path) -> Path:
    run = tmp_path / "old"
    shutil.copytree(OLD_RUN, run)
    assert not (run / "spec.yaml").read_text().startswith("format_version")  # format 1 as written
    return run


def toy_factory(spec, n):
    return PointReachTask(64)


def test_an_unversioned_run_spec_is_format_1_migrated_to_the_spec_its_checkpoint_recorded(old_run: Path) -> None:
    spec = read_run_spec(old_run)
    assert spec.format_version == FORMAT_VERSION
    assert spec_to_yaml(spec) == spec_to_yaml(six_iterations())
    recorded = torch.load(old_run / "checkpoints" / "latest.pt", weights_only=True)["spec_sha256"]
    assert sha256_text(spec_to_yaml(spec)) == recorded
    assert open_run(old_run).same_spec


def test_an_old_run_folder_evaluates_and_records_the_current_format(old_run: Path) -> None:
    rows = evaluate_run(old_run, toy_factory, 2, [], 0, modes=("deterministic",))
    assert rows and all(0.0 <= r["success_rate"] <= 1.0 for r in rows)
    evaluated = (old_run / "eval" / "spec.yaml").read_text()
    assert evaluated.startswith(f"format_version: {FORMAT_VERSION}\n")
    assert read_run_spec(old_run / "eval" / "spec.yaml") == read_run_spec(old_run)


def test_an_old_run_folder_diffs_against_one_of_the_current_format(old_run: Path, tmp_path: Path) -> None:
    new = tmp_path / "new"
    shutil.copytree(old_run, new)
    seed4 = read_run_spec(old_run).model_copy(update={"seed": 4})
    (new / "spec.yaml").write_text(run_spec_text(seed4))  # what a run writes now
    result = CliRunner().invoke(app, ["diff", str(old_run), str(new)])
    assert result.exit_code == 0, result.output
    assert "seed: 3 -> 4" in result.stdout and "format_version" not in result.stdout


def test_a_run_writes_its_spec_headed_by_the_format_and_hashes_the_spec_without_it(tmp_path: Path) -> None:
    spec = six_iterations()
    sha = RunFolder(tmp_path / "run", list(spec.reward)).write_spec(spec)
    text = (tmp_path / "run" / "spec.yaml").read_text()
    assert text.splitlines()[0] == f"format_version: {FORMAT_VERSION}"
    assert sha == sha256_text(text.split("\n", 1)[1]) == sha256_text((OLD_RUN / "spec.yaml").read_text())


def test_a_run_folder_of_a_newer_format_is_refused_in_one_line(old_run: Path, tmp_path: Path) -> None:
    path = old_run / "spec.yaml"
    path.write_text(f"format_version: {FORMAT_VERSION + 1}\n" + path.read_text())
    says = f"{path}: format_version {FORMAT_VERSION + 1} is newer than this dexspec reads (format versions 1 to 2)"
    with pytest.raises(RunSpecError, match="newer") as caught:
        read_run_spec(old_run)
    assert str(caught.value).startswith(says)
    with pytest.raises(RunFolderError) as refused:
        open_run(old_run)
    assert str(refused.value).startswith(says)
    other = tmp_path / "other"
    shutil.copytree(OLD_RUN, other)
    result = CliRunner().invoke(app, ["diff", str(other), str(old_run)])
    assert result.exit_code == 1 and result.stderr.strip().splitlines()[0].startswith(says), result.output
    assert len(result.stderr.strip().splitlines()) == 1
