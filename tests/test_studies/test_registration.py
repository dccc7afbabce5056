"""Holm's correction per family and the registration check (issue #25): a study is called registered only when its
registration commit precedes its first run's recorded start, and says it cannot be checked when runs recorded none."""

from __future__ import annotations

import csv
import json

import pytest

from studies import pages
from studies.registration import REGISTRATIONS, commit_time, corrected, registration_check
from studies.verdicts import holm, judge, markdown_table

ACTION_LEARNING_P = {"velocity": 0.0397, "acceleration": 0.0159, "torque": 0.0397, "torque_rate": 0.0079}


def test_holm_steps_down_and_keeps_the_order_given() -> None:
    adjusted = holm(list(ACTION_LEARNING_P.values()))
    assert adjusted == pytest.approx([0.0794, 0.0477, 0.0794, 0.0316])
    assert holm([0.01, None, 0.04]) == [pytest.approx(0.02), None, pytest.approx(0.04)]
    assert holm([0.6, 0.9]) == [1.0, 1.0]  # capped, and monotone in p


def findings(study: str = "action"):
    fast = [1.0, 1.1, 1.2, 1.3, 1.4]
    rows = [
        judge(study, "position learns best", "env steps", ("position", fast), (m, [3, 3, 3, 3, 3]), "higher")
        for m in ACTION_LEARNING_P
    ]
    rows.append(
        judge(
            study,
            "position induces the fewest vibrations",
            "RMS joint jerk, trained policies",
            ("position", fast),
            ("torque", [1.0, 1.2, 1.1, 1.3, 1.4]),
            "higher",
        )
    )
    return rows


def test_post_hoc_families_are_named_corrected_and_the_table_says_so() -> None:
    out = corrected("action", findings())
    learning = [f for f in out if f.claim == "position learns best"]
    assert {f.family for f in learning} == {"action: position learns best; env steps"}
    assert all(f.correction == "holm, 4 rows, post hoc" for f in learning)
    assert all(f.p_holm == pytest.approx(4 * f.p) for f in learning)  # all four p equal: each times 4
    assert out[-1].correction == "holm, 1 rows, post hoc" and out[-1].p_holm == out[-1].p
    table = markdown_table(out)
    assert "Holm p (family)" in table.splitlines()[0]
    assert table.count("0.032 survives (holm, 4 rows, post hoc)") == 4  # exact p 2/252 each, times 4
    assert "| 1 (holm, 1 rows, post hoc) |" in table  # not significant before: nothing to survive


def test_a_registered_family_is_taken_from_the_finding(monkeypatch) -> None:
    reg = REGISTRATIONS["action"]
    monkeypatch.setitem(REGISTRATIONS, "new", type(reg)(reg.commit, reg.family_of, families_registered=True))
    rows = [
        judge("new", "c", "m", ("a", [1, 2, 3, 4, 5]), ("b", [6, 7, 8, 9, 10]), "higher", family=name)
        for name in ("one", "one", "two")
    ]
    out = corrected("new", rows)
    assert [f.correction for f in out] == ["holm, 2 rows, registered"] * 2 + ["holm, 1 rows, registered"]


def test_registered_only_when_the_commit_precedes_the_first_recorded_start() -> None:
    committed = commit_time(REGISTRATIONS["reward"].commit)
    if committed is None:
        pytest.skip("not a git checkout with the registration commit")
    after, before = "2026-12-16T17:00:00.000+00:00", "2026-12-16T16:00:00.000+00:00"
    ok, line = registration_check("reward", [(0, after), (1, after)])
    assert ok is True and line.startswith("Registered: commit 8e94a52")
    ok, line = registration_check("reward", [(0, after), (1, before)])
    assert ok is False and line.startswith("NOT registered before its runs")
    same_second = committed.isoformat().replace("+00:00", ".500+00:00")
    assert registration_check("reward", [(0, same_second)])[0] is False  # commit times have whole seconds
    ok, line = registration_check("reward", [(0, after), (1, None)])
    assert ok is None and "registration cannot be checked from the data" in line.lower()
    assert "Registered" not in line
    # a follow-up is checked on its own seeds only: the study's earlier runs started before it was registered
    assert registration_check("reward10", [(0, before), (5, "2026-12-16T19:00:00+00:00")])[0] is True


def test_a_study_page_regenerated_from_committed_files_says_what_the_data_show(tmp_path) -> None:
    folder = tmp_path / "reward"
    folder.mkdir()
    rows = [f.to_dict() for f in findings("reward")]
    (folder / "findings.json").write_text(json.dumps({"command": "c", "code_versions": ["abc"], "findings": rows}))
    with (folder / "runs.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["config", "seed", "started_at"])
        w.writerow(["r1", 0, "2026-12-17T00:00:00+00:00"])
    if commit_time(REGISTRATIONS["reward"].commit) is None:
        pytest.skip("not a git checkout with the registration commit")
    _, _, registered = pages.refresh(folder)
    assert registered is True and "Registered: commit 8e94a52" in (folder / "README.md").read_text()
    with (folder / "runs.csv").open("w", newline="") as fh:  # runs.csv from before runs recorded their start
        csv.writer(fh).writerows([["config", "seed"], ["r1", 0]])
    _, _, registered = pages.refresh(folder)
    page = (folder / "README.md").read_text()
    assert registered is None and "Registration cannot be checked from the data" in page
    assert "registered in studies/results/PREREGISTRATION.md before" not in page


def test_issue_25_action_rows_form_their_own_named_families() -> None:
    """The pairwise higher-order learning rows and the paper's absolute Fourier rows are corrected in their own
    families (post hoc until registered), apart from the registered action rows."""
    from pathlib import Path

    from studies.action import fourier_findings, higher_order_findings
    from studies.metrics import StudyRun
    from studies.registration import FOURIER_FAMILY, HIGHER_ORDER_FAMILY

    modes = ("position", "velocity", "acceleration", "torque", "torque_rate")
    groups = {
        m: [
            StudyRun(m, s, Path(f"{m}{s}"), {"trained": True, "env_steps_to_trained": 1e5 * (i + 1) + s})
            for s in range(5)
        ]
        for i, m in enumerate(modes)
    }
    random = {
        m: {"paper_fourier": [0.1 * (i + 1) + 0.01 * e for e in range(4)], "full_scale_rms": 0.2}
        for i, m in enumerate(modes)
    }
    rows = higher_order_findings(groups) + fourier_findings(random, list(modes[1:])) + findings()
    out = corrected("action", rows)
    higher = [f for f in out if f.family == HIGHER_ORDER_FAMILY]
    assert [(f.a, f.b) for f in higher] == [("velocity", "acceleration"), ("torque", "torque_rate")]
    assert all(f.verdict == "reproduced" and f.correction == "holm, 2 rows, post hoc" for f in higher)
    fourier = [f for f in out if f.family == FOURIER_FAMILY]
    assert [f.b for f in fourier] == list(modes[1:]) and all(f.unit_of_n == "episodes" for f in fourier)
    assert all(f.correction == "holm, 4 rows, post hoc" for f in fourier)
    learning = [f for f in out if f.claim == "position learns best"]
    assert {f.family for f in learning} == {"action: position learns best; env steps"}


def test_a_study_without_training_runs_says_so_instead_of_counting_zero_runs() -> None:
    if commit_time(REGISTRATIONS["vibration"].commit) is None:
        pytest.skip("the round's registration commit is not in this checkout")
    registered, sentence = registration_check("vibration", [])
    assert registered is None
    assert sentence.startswith("No training runs") and REGISTRATIONS["vibration"].commit in sentence
    assert "0 runs" not in sentence


def test_the_rounds_studies_name_their_families_before_their_runs() -> None:
    from studies.round import STUDIES

    for study in STUDIES:
        assert REGISTRATIONS[study].families_registered, study
    rows = corrected("timestep", [f for f in findings("timestep")[:2]])
    assert {f.correction for f in rows} == {"holm, 2 rows, registered"}
