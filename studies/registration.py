"""Which commit registered each study, which rows form a family for the multiple-comparison correction, and whether
the data show that the registration came first.

A study may call itself "registered" only if the commit that wrote its metrics into PREREGISTRATION.md is older than
the start of its first run. Runs record their start (summary.json ``times.started_at``, UTC); runs made before they
did cannot show it, and the study's page then says so instead of claiming it.

Families: every study tests several rows at p < 0.05 each. The verdict table adds Holm's step-down adjusted p per
family. For the studies registered before this correction existed, the families below were chosen after their
results had been read (post hoc; the table says so); a new registration names its families and correction in
PREREGISTRATION.md and passes them to `studies.verdicts.judge` (``family=``), and its entry here says
``families_registered=True``.
"""

from __future__ import annotations

import dataclasses
import subprocess
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from studies.verdicts import Finding, holm

REPO = Path(__file__).resolve().parents[1]


def by_claim(f: Finding) -> str:
    """One family per claim of the study (e.g. reward: learning speed; smoothness)."""
    return f"{f.study}: {f.claim}"


def by_measure(f: Finding) -> str:
    """One family per claim and measure (action: learning; high-band share; jerk, random and trained together)."""
    return f"{f.study}: {f.claim}; {f.metric.split(',')[0]}"


#: Issue 25's action rows, each set its own family (`studies.action` names them on the rows, ``judge``'s family=).
HIGHER_ORDER_FAMILY = "action: higher-order learning (2 rows)"
FOURIER_FAMILY = "action: paper's absolute Fourier measure (4 rows)"
NAMED_FAMILIES = (HIGHER_ORDER_FAMILY, FOURIER_FAMILY)


def action_family(f: Finding) -> str:
    """The action study: the named families above for the rows that carry one, otherwise `by_measure` (post hoc,
    like the rest of the study until a registration names them)."""
    return f.family if f.family in NAMED_FAMILIES else by_measure(f)


def whole_study(f: Finding) -> str:
    """The study's rows are one family (sim2real's 14 rows: per plant and pooled, B and C)."""
    return f.study


def registered_family(f: Finding) -> str:
    """The family the registration named (`judge`'s ``family=``)."""
    return f.family or f.study


@dataclass(frozen=True)
class Registration:
    commit: str  # the commit that added the study's section to PREREGISTRATION.md
    family_of: Callable[[Finding], str]
    families_registered: bool = False  # False: families and correction chosen after the results were read
    correction: str = "holm"
    seeds: tuple[int, ...] | None = None  # the runs this registration covers (a follow-up: only its new seeds)


#: study -> its registration (commits of PREREGISTRATION.md, then at docs/results/; `git log --follow`).
REGISTRATIONS: dict[str, Registration] = {
    "reward": Registration("8e94a52", by_claim),
    "reward10": Registration("e141de5", by_claim, seeds=(5, 6, 7, 8, 9)),
    "action": Registration("8e94a52", action_family),
    "sim2real": Registration("8e94a52", whole_study),
    "robustness": Registration("8e94a52", whole_study),
    "gentleness": Registration("8e94a52", whole_study),
    "anchor": Registration("a4bbbce", whole_study),
    # The round of issue #25 (PREREGISTRATION.md, "Round registered 2026-12-21"): families named before the runs.
    **{
        study: Registration("4e93c5e", registered_family, families_registered=True)
        for study in ("action-replication", "vibration", "valve-hold", "box-demos", "valve3", "timestep")
    },
}


def corrected(study: str, findings: Sequence[Finding]) -> list[Finding]:
    """``findings`` with ``family``, ``p_holm`` and ``correction`` filled in from the study's registration (a study
    without one: each row its own family, uncorrected, said in ``correction``)."""
    reg = REGISTRATIONS.get(study)
    if reg is None:
        return [
            dataclasses.replace(f, family=f.family or f.study, p_holm=f.p, correction="none registered")
            for f in findings
        ]
    family_of = registered_family if reg.families_registered else reg.family_of
    named = [dataclasses.replace(f, family=family_of(f)) for f in findings]
    out = list(named)
    when = "registered" if reg.families_registered else "post hoc"
    for family in dict.fromkeys(f.family for f in named):
        index = [i for i, f in enumerate(named) if f.family == family]
        adjusted = holm([named[i].p for i in index])
        # a family added after the results were read says so in its name, whatever the study's registration did
        said = "post hoc" if "post hoc" in family else when
        for i, p in zip(index, adjusted, strict=True):
            out[i] = dataclasses.replace(named[i], p_holm=p, correction=f"{reg.correction}, {len(index)} rows, {said}")
    return out


def commit_time(commit: str) -> datetime | None:
    """The commit's committer time (UTC offset included), None where git or the commit is not at hand."""
    try:
        done = subprocess.run(
            ["git", "show", "-s", "--format=%cI", commit], cwd=REPO, capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if done.returncode != 0 or not done.stdout.strip():
        return None
    return datetime.fromisoformat(done.stdout.strip())


def _start(text: str | None) -> datetime | None:
    if not text:
        return None
    try:
        when = datetime.fromisoformat(text)
    except ValueError:
        return None
    return when if when.tzinfo is not None else None  # a time without its zone cannot be ordered against a commit


def registration_check(study: str, starts: Sequence[tuple[int, str | None]]) -> tuple[bool | None, str]:
    """(registered?, the sentence the study's page prints) from its runs' ``(seed, started_at)``: True only when the
    registration commit's time precedes the first run's start by at least a second (commit times have whole
    seconds); None when the data cannot show it (a run without a recorded start, or the commit not in this
    checkout); False when a run started first."""
    reg = REGISTRATIONS.get(study)
    if reg is None:
        return (
            False,
            f"No registration is recorded for {study} (studies/registration.py): its verdicts are exploratory.",
        )
    own = [(seed, text) for seed, text in starts if reg.seeds is None or seed in reg.seeds]
    where = f"commit {reg.commit} (studies/results/PREREGISTRATION.md)"
    committed = commit_time(reg.commit)
    if committed is None:
        return None, f"Registration cannot be checked from the data: {where} is not in this checkout's history."
    if not starts:
        return None, (
            f"No training runs: the rows are computed by the command above at the code named; the metrics and test "
            f"are those of {where}, committed {committed.isoformat()}."
        )
    unknown = sum(_start(text) is None for _, text in own)
    if not own or unknown:
        return None, (
            f"Registration cannot be checked from the data: {unknown or 'all'} of {len(own)} runs record no start time "
            f"(summary.json times.started_at); the metrics and test are those of {where}, committed "
            f"{committed.isoformat()}."
        )
    first = min(when for _, text in own if (when := _start(text)) is not None)
    if (first - committed).total_seconds() >= 1:
        return True, (
            f"Registered: {where}, committed {committed.isoformat()}, precedes the first run's start "
            f"({first.isoformat()})."
        )
    return False, (
        f"NOT registered before its runs: the first run started {first.isoformat()}, not after {where}, committed "
        f"{committed.isoformat()}; read its verdicts as exploratory."
    )
