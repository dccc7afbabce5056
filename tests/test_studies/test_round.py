"""The round of issue #25 trains at one code version: its queue refuses to add runs from another commit than its
existing runs' or from a dirty checkout, and its pages' run table comes from the committed runs.csv alone."""

from __future__ import annotations

import json

import pytest

from studies import round as study_round
from studies.round_pages import round_section


def _fake_run(root, commit: str, dirty: bool = False) -> None:
    folder = root / "valve-hold" / "valve_npg" / "seed0"
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"code_version": {"git_commit": commit, "git_dirty": dirty}}))


def test_queue_refuses_a_commit_other_than_the_rounds(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(study_round, "ROUND", tmp_path)
    _fake_run(tmp_path, "0" * 40)
    monkeypatch.setattr("dexspec.runtime.provenance.code_version", lambda: {"git_commit": "1" * 40, "git_dirty": False})
    with pytest.raises(SystemExit, match="trained on 0000000000000000000000000000000000000000.*worktree"):
        study_round.check_one_code_version()


def test_queue_refuses_a_dirty_checkout_and_accepts_its_own_commit(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(study_round, "ROUND", tmp_path)
    _fake_run(tmp_path, "1" * 40)
    monkeypatch.setattr("dexspec.runtime.provenance.code_version", lambda: {"git_commit": "1" * 40, "git_dirty": True})
    with pytest.raises(SystemExit, match="commit first"):
        study_round.check_one_code_version()
    monkeypatch.setattr("dexspec.runtime.provenance.code_version", lambda: {"git_commit": "1" * 40, "git_dirty": False})
    study_round.check_one_code_version()  # the round's own commit: no refusal


def test_round_page_tables_each_configuration_from_runs_csv(tmp_path) -> None:
    folder = tmp_path / "timestep"
    folder.mkdir()
    header = "config,seed,folder,trained,env_steps_to_trained,hold_env_steps,env_steps,iterations,wall_s,commit\n"
    rows = [
        "valve_npg,0,a,True,100000,200000,200000,30,1,abc1234",
        "valve_npg,1,b,True,300000,,900000,150,1,abc1234",
        "valve_npg,2,c,False,,,900000,150,1,abc1234",
    ]
    (folder / "runs.csv").write_text(header + "\n".join(rows) + "\n")
    text = round_section(folder)
    assert "| valve_npg | 2/3 | 2e+05 [1e+05-3e+05] | 1/3 | 2e+05 [2e+05-2e+05] | abc1234 |" in text
