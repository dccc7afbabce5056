"""A study's page (studies/results/<study>/README.md), written the same way after training (`findings.write_study`)
and from the committed files alone (`python -m studies readme`): the command, the code, whether the registration
came first (`registration.registration_check`), the chance level and the verdict table with its Holm column.

Regenerating from committed files needs no run folder: the findings come from findings.json, the runs' seeds and
starts from runs.csv, and the chance line from findings.json (``chance``) or, for a page written before it was
stored there, from the page itself.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

from studies.registration import corrected, registration_check
from studies.verdicts import Finding, findings_from_dicts, markdown_table

FAMILY_NOTE = (
    "Holm p (family): Holm's step-down adjusted p within the row's family (the rows corrected together, named in "
    "studies/registration.py), whether a p < 0.05 verdict survives it, and whether the family was registered or "
    "chosen after the results were read (post hoc). The verdict words are the registered, uncorrected rule."
)


def study_page(
    study: str,
    command: str,
    commits: list[str],
    registration: str,
    chance: str,
    findings: list[Finding],
    section: str = "",
) -> str:
    """The page's text; ``section`` (`study_section`) follows the verdict table."""
    lines = [
        f"# {study}",
        "",
        f"Command: `{command}` (code {', '.join(commits)}).",
        "",
        registration,
        "",
        chance,
        "",
        markdown_table(findings),
        FAMILY_NOTE,
        "",
    ]
    if section:
        lines += [section.rstrip("\n"), ""]
    return "\n".join(lines)


def study_section(folder: Path) -> str:
    """What a study's page adds below its verdicts, from the folder's committed files alone, so that the page is
    the same after training and from ``python -m studies readme``: sim2real's note that its plants are simulated and
    its leave-one-plant-out table (`studies.held_out.sim2real_section`); the round's per-configuration runs,
    amplitude matches and demo files (`studies.round_pages.round_section`); nothing for the other studies."""
    from studies.round import STUDIES
    from studies.round_pages import round_section

    if folder.name in STUDIES:
        return round_section(folder)
    if folder.name != "sim2real":
        return ""
    from studies.held_out import sim2real_section

    return sim2real_section(folder)


def run_starts(runs_csv: Path) -> list[tuple[int, str | None]]:
    """``(seed, started_at)`` of every run in a committed runs.csv (None where the column or the value is absent:
    runs made before runs recorded their start)."""
    if not runs_csv.is_file():
        return []
    with runs_csv.open(newline="") as fh:
        return [(int(row.get("seed") or 0), row.get("started_at") or None) for row in csv.DictReader(fh)]


def _chance(record: dict, page: Path) -> str:
    if record.get("chance"):
        return str(record["chance"])
    old = page.read_text().splitlines() if page.is_file() else []
    return next((line for line in old if line.startswith("Chance level")), "Chance level: not recorded.")


def refresh(folder: Path) -> tuple[list[Finding], dict, bool | None]:
    """Rewrite ``folder``/README.md (one study's) from its committed findings.json and runs.csv; returns the
    corrected findings, the findings.json record and the registration status."""
    study = folder.name
    record = json.loads((folder / "findings.json").read_text())
    findings = corrected(study, findings_from_dicts(record["findings"]))
    registered, sentence = registration_check(study, run_starts(folder / "runs.csv"))
    page = folder / "README.md"
    chance = _chance(record, page)
    text = study_page(
        study, record["command"], record["code_versions"], sentence, chance, findings, study_section(folder)
    )
    page.write_text(text)
    return findings, record, registered
