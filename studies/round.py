"""The round of issue #25's checks, registered in PREREGISTRATION.md ("Round registered 2026-12-21"): one queue of
independent runs at one code version, then one page per study.

    python -m studies round --queue        # train every run of the round (2 at a time), resumable, in order
    python -m studies round --judge        # the pages of every study whose runs have all finished

Runs lie in outputs/studies/round/<study>/<label>/seed<k>; each is one `dexspec run` (so a killed queue resumes
each unfinished run from its checkpoint). The queue's order is the registration's: a study that does not finish
in a session is reported as not done, with no verdict.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from studies import metrics as sm
from studies.verdicts import Finding, judge

REPO = Path(__file__).resolve().parents[1]
ROUND = REPO / "outputs" / "studies" / "round"
COMMON = ["++evaluation.stop_on=hold", "sim.threads=1"]
SEEDS = (0, 1, 2, 3, 4)
MODES = ("position", "velocity", "acceleration", "torque", "torque_rate")
DEMONSTRATOR = ROUND / "box-demos" / "demonstrator" / "seed100"
POLICY_DEMOS = ROUND / "box-demos" / "policy_demos.mcap"


@dataclasses.dataclass(frozen=True)
class Job:
    """One run of the round: a spec, its overrides, and the folder it trains in."""

    study: str
    label: str
    spec: str
    seed: int
    overrides: tuple[str, ...] = ()

    @property
    def folder(self) -> Path:
        return ROUND / self.study / self.label / f"seed{self.seed}"

    def command(self) -> list[str]:
        if (self.folder / "checkpoints" / "latest.pt").exists():
            return ["dexspec", "run", "--resume", str(self.folder), "--quiet"]
        return [
            "dexspec",
            "run",
            f"specs/{self.spec}.yaml",
            f"seed={self.seed}",
            *COMMON,
            *self.overrides,
            f"hydra.run.dir={self.folder}",
            "--quiet",
        ]

    def finished(self) -> bool:
        path = self.folder / "summary.json"
        return path.exists() and bool(json.loads(path.read_text()).get("finished"))


def jobs() -> dict[str, list[Job]]:
    """Every run of the round, by study, in the registered order."""
    policy_demos = (f"algorithm.dapg.demos={POLICY_DEMOS}",)
    return {
        "action-replication": [
            Job("action-replication", m, "valve_npg", s, (f"action={m}",)) for m in MODES for s in (5, 6, 7, 8, 9)
        ],
        "valve-hold": [Job("valve-hold", spec, spec, s) for spec in ("valve_npg", "valve_dapg") for s in SEEDS],
        "box-demos": [Job("box-demos", "scripted", "box_dapg", s) for s in SEEDS]
        + [Job("box-demos", "box_npg", "box_npg", s) for s in SEEDS],
        "valve3": [Job("valve3", spec, spec, s) for spec in ("robel_valve3_npg", "robel_valve3_dapg") for s in SEEDS],
        "timestep": [
            Job("timestep", spec, spec, s, ("sim.timestep=0.0025",))
            for spec in ("valve_npg", "valve_dapg")
            for s in SEEDS
        ],
        "box-demos-policy": [Job("box-demos", "policy", "box_dapg", s, policy_demos) for s in SEEDS],
    }


def _run(command: list[str], log: Path) -> int:
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as fh:
        fh.write("$ " + " ".join(command) + "\n")
        fh.flush()
        return subprocess.run(command, cwd=REPO, stdout=fh, stderr=subprocess.STDOUT).returncode


def _train(job: Job) -> None:
    if not job.finished():
        code = _run(job.command(), ROUND / "queue.log")
        print(f"{job.study}/{job.label}/seed{job.seed}: exit {code}", flush=True)


def _demonstrator_chain() -> None:
    """box-demos' demonstrator, its demos, then the five box_dapg runs on them: one slot, in sequence."""
    demonstrator = Job("box-demos", "demonstrator", "box_npg", 100)
    _train(demonstrator)
    if not POLICY_DEMOS.exists():
        generate = ["dexspec", "demos", "generate", "specs/box_dapg.yaml", "--policy", str(DEMONSTRATOR)]
        generate += ["--checkpoint", "hold", "--n", "20", "--seed", "0", "--out", str(POLICY_DEMOS)]
        print(f"demos: exit {_run(generate, ROUND / 'queue.log')}", flush=True)
    for job in jobs()["box-demos-policy"]:
        _train(job)


def round_commits() -> set[str]:
    """The code versions the round's existing runs trained on (summary.json ``code_version``)."""
    out = set()
    for path in ROUND.glob("*/*/seed*/summary.json"):
        version = json.loads(path.read_text()).get("code_version") or {}
        out.add(f"{version.get('git_commit', '?')}{' dirty' if version.get('git_dirty') else ''}")
    return out


def check_one_code_version() -> None:
    """The round is registered to run at one code version: refuse to add runs from a dirty checkout or from another
    commit than the round's existing runs (resume those on their own commit: ``git worktree add DIR COMMIT``)."""
    from dexspec.runtime.provenance import code_version

    here = code_version()
    mine = f"{here.get('git_commit', '?')}{' dirty' if here.get('git_dirty') else ''}"
    if here.get("git_dirty") or not here.get("git_commit"):
        raise SystemExit(f"studies round: the checkout is {mine or 'not a git checkout'}; commit first")
    others = round_commits() - {mine}
    if others:
        raise SystemExit(
            f"studies round: its runs in {ROUND} trained on {', '.join(sorted(others))}, this checkout is {mine}; "
            "continue the round in a worktree at that commit"
        )


def queue(parallel: int = 2) -> None:
    """Train the round: the demonstrator chain in one slot, every other run in registered order in the rest."""
    check_one_code_version()
    rest = [job for study, js in jobs().items() if study != "box-demos-policy" for job in js]
    with ThreadPoolExecutor(parallel) as pool:
        chain = pool.submit(_demonstrator_chain)
        for future in [pool.submit(_train, job) for job in rest]:
            future.result()
        chain.result()


def study_runs(study: str, labels: tuple[str, ...] | None = None) -> list[sm.StudyRun]:
    """The finished runs of a study (or of some of its labels), as the study pages read them."""
    out = []
    for job in [j for js in jobs().values() for j in js if j.study == study]:
        if (labels is None or job.label in labels) and job.finished():
            summary = json.loads((job.folder / "summary.json").read_text())
            out.append(sm.StudyRun(job.label, job.seed, job.folder, summary))
    return out


def with_family(findings: list[Finding], family: str) -> list[Finding]:
    return [dataclasses.replace(f, family=family) for f in findings]


def committed_action_runs() -> list[sm.StudyRun]:
    """Seeds 0-4 of the first action study (code d58d325), from its committed runs.csv: the learning numbers only."""
    out = []
    with (REPO / "studies" / "results" / "action" / "runs.csv").open(newline="") as fh:
        for row in csv.DictReader(fh):
            summary = {
                "trained": row["trained"] == "True",
                "env_steps_to_trained": float(row["env_steps_to_trained"]) if row["env_steps_to_trained"] else None,
                "env_steps": float(row["env_steps"]),
            }
            run = sm.StudyRun(row["config"], int(row["seed"]), REPO / row["folder"], summary)
            if all((r.label, r.seed) != (run.label, run.seed) for r in out):  # the committed file repeats a block
                out.append(run)
    return out


def same_commit_action_runs(replication: list[sm.StudyRun]) -> list[sm.StudyRun]:
    """Seeds 0-4 of the action study rerun on the replication's commit (outputs/studies/action), or [] if any of them
    ran elsewhere or is missing: pooling is at one code version or not at all."""
    from studies.findings import read_sweep

    if not (REPO / "outputs" / "studies" / "action" / "sweep.json").exists():
        return []
    commits = {(r.summary.get("code_version") or {}).get("git_commit") for r in replication}
    runs = read_sweep("action")
    same = {(r.summary.get("code_version") or {}).get("git_commit") for r in runs} == commits
    return runs if same and len(runs) == 25 and all(r.summary.get("finished") for r in runs) else []


def no_direction(findings: list[Finding]) -> list[Finding]:
    """Rows registered without a direction: a p < 0.05 difference is "measured higher/lower"."""
    out = []
    for f in findings:
        if f.p is not None and f.p < 0.05 and f.difference is not None:
            f = dataclasses.replace(f, verdict=f"measured {'lower' if f.difference < 0 else 'higher'}")
        elif f.p is not None:
            f = dataclasses.replace(f, verdict=f"not distinguishable at {f.n_a} vs {f.n_b} seeds")
        out.append(f)
    return out


def action_replication() -> tuple[list[Finding], list[sm.StudyRun], dict]:
    runs = study_runs("action-replication")
    g = sm.by_label(runs)
    study, claim = "action-replication", "position learns best"
    out = with_family([sm.learning_finding(study, claim, g, "position", m) for m in MODES[1:]], f"{study}: learning")
    higher = "higher-order derivatives are harder to learn"
    pairs = (("velocity", "acceleration"), ("torque", "torque_rate"))
    out += with_family([sm.learning_finding(study, higher, g, a, b) for a, b in pairs], f"{study}: higher order")
    per_run = sm.trained_policy_metrics(runs)
    for key, label in (("high_band_share", "high-band share"), ("jerk", "jerk")):
        rows = [
            judge(
                study,
                "position induces the fewest vibrations",
                f"{label} of the trained policy",
                ("position", sm.metric_values(g["position"], per_run, key)),
                (m, sm.metric_values(g[m], per_run, key)),
                "higher",
            )
            for m in MODES[1:]
        ]
        out += with_family(rows, f"{study}: {label}, trained")
    pooled_groups = sm.by_label(committed_action_runs() + runs)
    pooled = "action, seeds 0-9 (pooled, descriptive; seeds 0-4 on d58d325)"
    rows = [sm.learning_finding(pooled, claim, pooled_groups, "position", m) for m in MODES[1:]]
    rows += [sm.learning_finding(pooled, higher, pooled_groups, a, b) for a, b in pairs]
    rows = [dataclasses.replace(f, verdict=f"descriptive: {f.verdict}") for f in rows]
    out += with_family(rows, "descriptive: pooled over two code versions")
    regenerated = same_commit_action_runs(runs)
    if regenerated:  # post hoc: seeds 0-4 were rerun on the round's commit (python -m studies action), after the fact
        one = sm.by_label(regenerated + runs)
        pooled = "action, seeds 0-9 at one code version (pooled, post hoc, descriptive)"
        rows = [sm.learning_finding(pooled, claim, one, "position", m) for m in MODES[1:]]
        rows += [sm.learning_finding(pooled, higher, one, a, b) for a, b in pairs]
        rows = [dataclasses.replace(f, verdict=f"descriptive: {f.verdict}") for f in rows]
        out += with_family(rows, "descriptive: pooled at one code version, post hoc")
    return out, runs, {"trained_policies": {sm_rel(k): v for k, v in per_run.items()}}


def sm_rel(path: str) -> str:
    p = Path(path)
    return str(p.relative_to(REPO)) if p.is_relative_to(REPO) else path


def learning_pairs(study: str, pairs: list[tuple[str, str]], groups: dict, family: str) -> list[Finding]:
    claim = "no direction registered"
    return no_direction(with_family([sm.learning_finding(study, claim, groups, a, b) for a, b in pairs], family))


def valve_hold() -> tuple[list[Finding], list[sm.StudyRun], dict]:
    runs = study_runs("valve-hold")
    g = sm.by_label(runs)
    held = [r for r in runs if r.summary.get("hold_at")]
    per_run = sm.trained_policy_metrics(held, checkpoint="hold")
    out = []
    for key, label in sm.GENTLENESS:
        out.append(
            judge(
                "valve-hold",
                "DAPG's policies are more gentle",
                f"{label}, policy at its confirmed hold",
                ("NPG", sm.metric_values(g.get("valve_npg", []), per_run, key)),
                ("DAPG", sm.metric_values(g.get("valve_dapg", []), per_run, key)),
                "lower",
                note=f"held {sum(r.label == 'valve_npg' for r in held)}/{len(g.get('valve_npg', []))} vs "
                f"{sum(r.label == 'valve_dapg' for r in held)}/{len(g.get('valve_dapg', []))}",
                family="gentleness at hold",
            )
        )
    return out, runs, {"hold_policies": {sm_rel(k): v for k, v in per_run.items()}}


def box_demos() -> tuple[list[Finding], list[sm.StudyRun], dict]:
    runs = study_runs("box-demos", ("scripted", "policy", "box_npg"))
    g = sm.by_label(runs)
    study = "box-demos"
    rows = [
        sm.learning_finding(study, "better demos make DAPG faster", g, "scripted", "policy", expect="lower"),
        sm.learning_finding(study, "DAPG learns faster than TNPG", g, "box_npg", "policy", expect="lower"),
    ]
    return with_family(rows, study), runs, {"demos": demo_summaries()}


def demo_summaries() -> dict[str, str]:
    """`dexspec demos show` of both demo files: their length, return and success beside the verdicts."""
    out = {}
    for name, path in (("scripted", REPO / "specs" / "demos" / "box_20.mcap"), ("policy", POLICY_DEMOS)):
        if path.exists():
            done = subprocess.run(["dexspec", "demos", "show", str(path)], cwd=REPO, capture_output=True, text=True)
            out[name] = done.stdout.strip()
    return out


def valve3() -> tuple[list[Finding], list[sm.StudyRun], dict]:
    runs = study_runs("valve3") + study_runs("valve-hold")
    pairs = [("valve_npg", "robel_valve3_npg"), ("valve_dapg", "robel_valve3_dapg")]
    return learning_pairs("valve3", pairs, sm.by_label(runs), "valve3"), runs, {}


def timestep() -> tuple[list[Finding], list[sm.StudyRun], dict]:
    fine = [dataclasses.replace(r, label=f"{r.label} 2.5 ms") for r in study_runs("timestep")]
    runs = study_runs("valve-hold") + fine
    pairs = [("valve_npg", "valve_npg 2.5 ms"), ("valve_dapg", "valve_dapg 2.5 ms")]
    return learning_pairs("timestep", pairs, sm.by_label(runs), "timestep"), runs, {}


def vibration() -> tuple[list[Finding], list[sm.StudyRun], dict]:
    """Random actions only (no runs): matched high-band share and jerk, and the paper's absolute Fourier measure."""
    from dexspec.schema.loader import load_spec

    specs = {m: load_spec(REPO / "specs" / "valve_npg.yaml", [f"action={m}"]) for m in MODES}
    random = sm.random_action_vibration(specs)
    out = []
    for key, label, family in (
        ("high_band_share", "high-band (>2 Hz) share, random actions at matched amplitude", "high-band share, matched"),
        ("jerk", "RMS joint jerk, random actions at matched amplitude", "jerk, matched"),
        ("paper_fourier", "paper's Fourier measure (rad), full-scale random actions", "paper's Fourier measure"),
    ):
        rows = [
            judge(
                "vibration",
                "position induces the fewest vibrations",
                label,
                ("position", random["position"][key]),
                (m, random[m][key]),
                "higher",
                unit_of_n="episodes",
                note=sm.amplitude_note(random, m) if "matched" in family else "",
            )
            for m in MODES[1:]
        ]
        out += with_family(rows, f"vibration: {family}")
    return out, [], {"random_actions": random}


STUDIES = {
    "vibration": vibration,
    "action-replication": action_replication,
    "valve-hold": valve_hold,
    "box-demos": box_demos,
    "valve3": valve3,
    "timestep": timestep,
}


def complete(study: str) -> bool:
    """Every registered run of the study has finished (box-demos: its policy-demo runs too; vibration has none)."""
    if study == "vibration":
        return True
    own = [j for js in jobs().values() for j in js if j.study == study]
    return bool(own) and all(j.finished() for j in own)


def judge_all() -> None:
    from studies.findings import write_study

    for study, make in STUDIES.items():
        if not complete(study):
            done = [j for js in jobs().values() for j in js if j.study == study and j.finished()]
            print(f"{study}: not done ({len(done)} runs finished); no verdict", flush=True)
            continue
        findings, runs, extra = make()
        write_study(study, findings, runs, extra, "python -m studies round --judge")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m studies round", description=__doc__)
    parser.add_argument("--queue", action="store_true", help="train the round's runs (resumable)")
    parser.add_argument("--judge", action="store_true", help="write the pages of the finished studies")
    parser.add_argument("--parallel", type=int, default=2)
    args = parser.parse_args(argv)
    if args.queue:
        queue(args.parallel)
    if args.judge:
        judge_all()
    return 0


if __name__ == "__main__":
    sys.exit(main())
