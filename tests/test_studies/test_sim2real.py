"""The sim2real page (issue 25): its held-out plants are named as simulated, and the leave-one-plant-out sensitivity
is computed from the committed findings.json and runs.csv alone, so `python -m studies readme` regenerates it."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from conftest import REPO

from studies import pages
from studies.held_out import SIMULATED, leave_one_plant_out, lopo_from_committed, lopo_markdown
from studies.verdicts import judge

PLANTS = ["kp0.35_kd1.8", "friction2.0", "latency1"]


def synthetic_table() -> tuple[dict[str, dict[str, float]], dict[str, str]]:
    """A fails only on the kp plant; B succeeds everywhere; C fails latency1 half the time: without kp, B = A."""
    table, labels = {}, {}
    for i in range(5):
        for label, row in (
            ("A", {"kp0.35_kd1.8": 0.0, "friction2.0": 1.0, "latency1": 1.0}),
            ("B", {"kp0.35_kd1.8": 1.0, "friction2.0": 1.0, "latency1": 1.0}),
            ("C", {"kp0.35_kd1.8": 1.0, "friction2.0": 1.0, "latency1": 0.5 + 0.01 * i}),
        ):
            folder = f"outputs/studies/sim2real/{label}{i}"
            table[folder], labels[folder] = {"nominal": 1.0, **row}, label
    return table, labels


def test_leave_one_plant_out_pools_the_other_plants() -> None:
    table, labels = synthetic_table()
    rows = leave_one_plant_out(table, labels, PLANTS)
    assert [(r["left_out"], r["b"]) for r in rows] == [(p, b) for p in PLANTS for b in ("B", "C")]
    by = {(r["left_out"], r["b"]): r for r in rows}
    without_kp = by[("kp0.35_kd1.8", "B")]
    assert without_kp["mean_a"] == pytest.approx(1.0) and without_kp["difference"] == pytest.approx(0.0)
    with_kp = by[("latency1", "B")]  # kp and friction kept: A averages 0.5, B 1.0
    assert with_kp["mean_a"] == pytest.approx(0.5) and with_kp["difference"] == pytest.approx(0.5)
    assert with_kp["p"] == pytest.approx(2 / 252)  # the smallest two-sided p at 5 vs 5, 0.0079
    assert by[("kp0.35_kd1.8", "C")]["difference"] == pytest.approx((0.5 + 0.02 + 1.0) / 2 - 1.0)
    assert {r["n_a"] for r in rows} == {5} and {r["n_b"] for r in rows} == {5}


def write_folder(folder: Path) -> Path:
    table, labels = synthetic_table()
    folder.mkdir(parents=True)
    row = judge("sim2real", "claim", "pooled", ("A", [0.0, 0.1]), ("B", [1.0, 0.9]), "higher").to_dict()
    record = {"command": "python -m studies sim2real", "code_versions": ["abc1234"], "findings": [row]}
    (folder / "findings.json").write_text(json.dumps({**record, "data": {"success_by_run_and_plant": table}}))
    with (folder / "runs.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["config", "seed", "folder"])
        for i, (path, label) in enumerate(labels.items()):
            w.writerow([label, i % 5, path])
    return folder


def test_the_page_names_the_plants_simulated_and_carries_the_table(tmp_path: Path) -> None:
    folder = write_folder(tmp_path / "sim2real")
    assert len(lopo_from_committed(folder)) == 2 * len(PLANTS)  # the plants every run has, never "nominal"
    pages.refresh(folder)
    text = (folder / "README.md").read_text()
    assert SIMULATED in text and "simulated" in SIMULATED
    assert "## Leave one plant out (descriptive, no verdicts)" in text
    assert "| kp0.35_kd1.8 | B | 1 | 1 | 0 [" in text
    other = write_folder(tmp_path / "anchor")
    pages.refresh(other)
    assert "Leave one plant out" not in (other / "README.md").read_text()  # only sim2real's page


def test_the_committed_page_carries_the_leave_one_plant_out_table_of_its_own_data() -> None:
    """Issue 25: the page's leave-one-plant-out table is recomputed from the folder's committed per-run table (12
    rows: 6 plants x B, C), so the page can be regenerated, and checked, without a run folder."""
    folder = REPO / "studies" / "results" / "sim2real"
    rows = lopo_from_committed(folder)
    assert len(rows) == 12 and {r["b"] for r in rows} == {"B", "C"}
    assert lopo_markdown(rows) in (folder / "README.md").read_text()
