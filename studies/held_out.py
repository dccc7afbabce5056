"""The sim-to-real study's registered metric: each A / B / C policy's success on the held-out plants.

Every run's confirmed-trained policy (the final policy where a run never trained) is evaluated deterministically,
30 rollouts a plant, on `dexspec.analysis.plants.held_out_plants` (studies/results/PREREGISTRATION.md, study 3).
The plants are simulations (the trained claw with one physical parameter changed), not the real robot the paper
transferred to; the page and the pooled row say so. `leave_one_plant_out` is the descriptive sensitivity of the
pooled rows to each plant, computed from the committed findings.json and runs.csv alone (`sim2real_section`, which
the study's page carries whenever it is written, also by ``python -m studies readme``).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from dexspec.analysis.plants import HELD_OUT_PLANTS, evaluate_on_plants
from dexspec.analysis.stats import compare
from studies.verdicts import Finding, judge

ROLLOUTS = 30
CLAIM = "randomizing PID gains and friction is crucial"
SIMULATED = (
    "The held-out plants are simulated: the trained MuJoCo claw with one parameter changed (servo gains, friction, "
    "latency, deadband, servo torque, observation noise), not the real robot of the paper's claim; these rows test "
    "transfer to unseen simulated plants only."
)


def sim2real_findings(runs: list) -> tuple[list[Finding], dict]:
    """The registered rows (B vs A and C vs A, pooled and per plant) from the runs (`metrics.StudyRun`s), and the
    per-run per-plant success table findings.json keeps (what `leave_one_plant_out` recomputes from)."""
    from studies import metrics as sm
    from studies.findings import rel

    table: dict[str, dict[str, float]] = {}  # run folder -> plant -> success rate
    for run in runs:
        rows = evaluate_on_plants(run.path, rollouts=ROLLOUTS, checkpoint="trained" if run.trained else "latest")
        table[str(run.path)] = {row["plant"]: float(row["success_rate"]) for row in rows}
    groups = sm.by_label(runs)
    plants = [p for p in HELD_OUT_PLANTS if all(p in table[str(r.path)] for r in runs)]

    def values(label: str, plant: str | None) -> list[float | None]:
        out: list[float | None] = []
        for r in groups.get(label, []):
            row = table[str(r.path)]
            out.append(sum(row[p] for p in plants) / len(plants) if plant is None else row[plant])
        return out

    pooled = f"mean success on the {len(plants)} simulated held-out plants (30 det. rollouts each)"
    findings = [
        judge(
            "sim2real",
            CLAIM,
            pooled if plant is None else f"success on simulated held-out plant {plant}",
            ("A", values("A", plant)),
            (b, values(b, plant)),
            "higher",
        )  # fmt: skip
        for plant in (None, *plants)
        for b in ("B", "C")
    ]
    return findings, {"success_by_run_and_plant": {rel(k): v for k, v in table.items()}}


def leave_one_plant_out(
    table: Mapping[str, Mapping[str, float]], labels: Mapping[str, str], plants: Sequence[str]
) -> list[dict]:
    """For each plant left out: B vs A and C vs A on each run's mean success over the remaining plants (the pooled
    row's metric without that plant), with `compare`'s difference, 95% bootstrap interval and permutation p.
    ``table``: run folder -> plant -> success; ``labels``: run folder -> A / B / C. Descriptive: no verdicts."""
    rows = []
    for left_out in plants:
        kept = [p for p in plants if p != left_out]

        def pooled(label: str, kept: list[str] = kept) -> list[float]:
            return [sum(table[f][p] for p in kept) / len(kept) for f in table if labels.get(f) == label]

        a = pooled("A")
        for b in ("B", "C"):
            values = pooled(b)
            c = compare(a, values)
            mean_a, mean_b = sum(a) / len(a), sum(values) / len(values)
            rows.append(
                {"left_out": left_out, "b": b, "mean_a": mean_a, "mean_b": mean_b, "difference": c.difference,
                 "low": c.low, "high": c.high, "p": c.p_value, "n_a": c.n_a, "n_b": c.n_b}
            )  # fmt: skip
    return rows


def lopo_from_committed(folder: Path) -> list[dict]:
    """`leave_one_plant_out` from a committed study folder: findings.json's ``success_by_run_and_plant`` and the
    configuration of each run folder in runs.csv; the plants are those every run was evaluated on, in
    `HELD_OUT_PLANTS`' order (the nominal row is no held-out plant)."""
    table = json.loads((folder / "findings.json").read_text())["data"]["success_by_run_and_plant"]
    with (folder / "runs.csv").open(newline="") as fh:
        labels = {row["folder"]: row["config"] for row in csv.DictReader(fh)}
    plants = [p for p in HELD_OUT_PLANTS if all(p in row for row in table.values())]
    return leave_one_plant_out(table, labels, plants)


def lopo_markdown(rows: Sequence[dict]) -> str:
    """The sensitivity table the sim2real page prints."""

    def num(x: float | None) -> str:
        return "-" if x is None else f"{x:.3g}"

    lines = [
        "| plant left out | B | mean A | mean B | B - A [95% CI] | p |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['left_out']} | {r['b']} | {num(r['mean_a'])} | {num(r['mean_b'])} | {num(r['difference'])} "
            f"[{num(r['low'])}, {num(r['high'])}] | {num(r['p'])} |"
        )
    return "\n".join(lines) + "\n"


def sim2real_section(folder: Path) -> str:
    """What the sim2real page adds below its verdicts: that the plants are simulated, and the leave-one-plant-out
    table (from the folder's committed files; empty where findings.json holds no per-run table)."""
    try:
        rows = lopo_from_committed(folder)
    except (OSError, KeyError, ValueError):
        rows = []
    parts = [SIMULATED, ""]
    if rows:
        parts += [
            "## Leave one plant out (descriptive, no verdicts)",
            "",
            "The pooled rows again, each time without one plant: each run's mean success over the other "
            f"{len({r['left_out'] for r in rows}) - 1} plants, B or C against A over seeds "
            "(the same test, uncorrected; not registered). "
            "Computed from this folder's findings.json (success_by_run_and_plant) and runs.csv.",
            "",
            lopo_markdown(rows),
        ]
    return "\n".join(parts)
