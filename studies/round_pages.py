"""What a round study's page shows below its verdicts (`studies.pages.study_section`), from its committed runs.csv and
findings.json alone, so `python -m studies readme` rewrites it the same: each configuration's runs, the vibration's
amplitude match, the box demo files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from studies.round import MODES, REPO


def _median_range(values: list[float]) -> str:
    if not values:
        return "-"
    ordered = sorted(values)
    n = len(ordered)
    median = ordered[n // 2] if n % 2 else 0.5 * (ordered[n // 2 - 1] + ordered[n // 2])
    return f"{median:.3g} [{ordered[0]:.3g}-{ordered[-1]:.3g}]"


def round_section(folder: Path) -> str:
    """Below a round study's verdicts, from its committed runs.csv and findings.json alone (so `python -m studies
    readme` rewrites it the same): each configuration's runs, the vibration's amplitude match, the box demo files."""
    lines = []
    runs_csv = folder / "runs.csv"
    rows = list(csv.DictReader(runs_csv.open(newline=""))) if runs_csv.is_file() else []
    if rows:
        lines += [
            "## Runs (descriptive)",
            "",
            "| configuration | trained | env steps to trained, median [range] | held | env steps to hold | code |",
            "|---|---|---|---|---|---|",
        ]
        for label in dict.fromkeys(r["config"] for r in rows):
            own = [r for r in rows if r["config"] == label]
            trained = [float(r["env_steps_to_trained"]) for r in own if r["env_steps_to_trained"]]
            held = [float(r["hold_env_steps"]) for r in own if r["hold_env_steps"]]
            commits = ", ".join(sorted({r["commit"] for r in own}))
            lines.append(
                f"| {label} | {len(trained)}/{len(own)} | {_median_range(trained)} | {len(held)}/{len(own)} | "
                f"{_median_range(held)} | {commits} |"
            )
        lines.append("")
    record = folder / "findings.json"
    data = json.loads(record.read_text()).get("data", {}) if record.is_file() else {}
    random = data.get("random_actions")
    if random:
        target = random["_target_rms"]
        lines += [
            "## Amplitude match (random actions)",
            "",
            f"Target: {target['value']:.3f} rad, {target['rule']} ({target['mode']}).",
            "",
            "| mode | action scale | achieved RMS (rad) | full-scale RMS (rad) |",
            "|---|---|---|---|",
        ]
        for mode in MODES:
            r = random[mode]
            lines.append(f"| {mode} | {r['scale']:.3f} | {r['achieved_rms']:.3f} | {r['full_scale_rms']:.3f} |")
        lines.append("")
    demos = data.get("demos")
    if demos:
        lines += ["## Demo files (`dexspec demos show`)", ""]
        for name, text in demos.items():
            lines += [f"{name}:", "", "```", text.replace(str(REPO) + "/", ""), "```", ""]
    return "\n".join(lines)
