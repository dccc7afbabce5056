"""The paper's findings, one command per study, at the specs' full budget over 5 seeds (studies/results/).

    python -m studies reward       # r1 / r2 / r3
    python -m studies reward10     # the registered follow-up: seeds 5-9 (replication) and 0-9 pooled
    python -m studies action       # position / velocity / acceleration / torque / torque_rate + vibration
    python -m studies sim2real     # A / B / C on held-out plants
    python -m studies anchor       # robot.goal_anchor previous / measured (ROBEL's goal window)
    python -m studies robustness   # NPG vs DAPG: initial valve angle and noise sweeps
    python -m studies gentleness   # NPG vs DAPG: peak speeds, action smoothness
    python -m studies readme       # studies/results/README.md and docs/results.md's tables, from every findings.json

A study trains its sweep with `dexspec run -m` into outputs/studies/<study> (a finished sweep is reused, an
unfinished one resumed), computes the metrics registered in studies/results/PREREGISTRATION.md (before any result was
read), compares configurations with `studies.verdicts.judge` and writes studies/results/<study>/: README.md,
findings.json, runs.csv and `dexspec report`'s plots. robustness and gentleness read the valve_npg / valve_dapg runs of
`python -m studies training-times --specs valve_npg valve_dapg --seeds 0 1 2 3 4` (outputs/bench/).
Committed files hold paths relative to the repository.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

from dexspec.analysis.report import build_report
from dexspec.schema.overrides import split_text
from studies import metrics as sm
from studies.pages import FAMILY_NOTE, refresh, study_page, study_section
from studies.registration import corrected, registration_check
from studies.verdicts import Finding, judge, markdown_table

REPO = Path(__file__).resolve().parents[1]
COMMON = ["++evaluation.stop_on=hold", "sim.threads=1"]
SWEEPS = {  # study -> (spec, swept key, values, the paper's claim)
    "reward": ("valve_npg", "reward", ["r1", "r2", "r3"]),
    "action": ("valve_npg", "action", ["position", "velocity", "acceleration", "torque", "torque_rate"]),
    "sim2real": ("valve_npg", "sim2real", ["A", "B", "C"]),
    "anchor": ("valve_npg", "++robot.goal_anchor", ["previous", "measured"]),
}
SEEDS = [0, 1, 2, 3, 4]
# Registered follow-ups (PREREGISTRATION.md): study -> (the study it extends, its own seeds, the commit it trains on).
FOLLOW_UPS = {"reward10": ("reward", [5, 6, 7, 8, 9], "d58d325")}


def base_study(study: str) -> str:
    return FOLLOW_UPS[study][0] if study in FOLLOW_UPS else study


def rel(path: Path | str) -> str:
    """A path as committed: relative to the repository where it lies inside it."""
    p = Path(os.path.abspath(path))  # not resolve(): outputs/ may be a link to another disk
    return str(p.relative_to(REPO)) if p.is_relative_to(REPO) else str(path)


def sweep_command(study: str, seeds: list[int], jobs: int) -> list[str]:
    spec, key, values = SWEEPS[base_study(study)]
    return [
        "dexspec",
        "run",
        f"specs/{spec}.yaml",
        "-m",
        f"{key}={','.join(values)}",
        f"seed={','.join(map(str, seeds))}",
        *COMMON,
        "hydra/launcher=joblib",
        f"hydra.launcher.n_jobs={jobs}",
        f"hydra.sweep.dir=outputs/studies/{study}",
        "--quiet",
    ]


def run_sweep(study: str, seeds: list[int], jobs: int) -> Path:
    """Train the study's sweep, or finish it, or reuse it when every job has finished."""
    folder = REPO / "outputs" / "studies" / study
    runs = read_sweep(study) if (folder / "sweep.json").exists() else []
    expected = len(SWEEPS[base_study(study)][2]) * len(seeds)
    if len(runs) == expected and all(r.summary.get("finished") for r in runs):
        return folder
    command = ["dexspec", "run", "--resume", str(folder)] if runs else sweep_command(study, seeds, jobs)
    print("$", " ".join(command), flush=True)
    subprocess.run(command, cwd=REPO, check=True)
    return folder


def run_follow_up(study: str, seeds: list[int], commit: str, jobs: int) -> Path:
    """Train a follow-up's seeds on the commit its study ran on (a clone at that commit, sharing outputs/), so that
    its runs differ from the study's only in their seeds; reused once finished."""
    folder = REPO / "outputs" / "studies" / study
    runs = read_sweep(study) if (folder / "sweep.json").exists() else []
    if len(runs) == len(SWEEPS[base_study(study)][2]) * len(seeds) and all(r.summary.get("finished") for r in runs):
        return folder
    clone = REPO / "outputs" / f"code-{commit}"
    if not clone.exists():
        subprocess.run(["git", "clone", "-q", str(REPO), str(clone)], check=True)
        subprocess.run(["git", "-C", str(clone), "checkout", "-q", commit], check=True)
        (clone / "outputs").symlink_to(REPO / "outputs")
    command = ["dexspec", "run", "--resume", str(folder)] if runs else sweep_command(study, seeds, jobs)
    print(f"$ (at {commit})", " ".join(command), flush=True)
    subprocess.run(command, cwd=clone, env={**os.environ, "PYTHONPATH": str(clone)}, check=True)
    return folder


def read_sweep(study: str) -> list[sm.StudyRun]:
    """The sweep's jobs with their swept value, from sweep.json (job order = folder number)."""
    folder = REPO / "outputs" / "studies" / study
    key = split_text(SWEEPS[base_study(study)][1])[1]  # the field, without the ++ its override is given with
    jobs = json.loads((folder / "sweep.json").read_text())["jobs"]
    runs = []
    for i, job in enumerate(jobs):
        summary_path = folder / str(i) / "summary.json"
        if not summary_path.exists():
            continue
        values = {key: value for _, key, value in map(split_text, job["overrides"]) if value is not None}
        runs.append(
            sm.StudyRun(values[key], int(values.get("seed", 0)), folder / str(i), json.loads(summary_path.read_text()))
        )
    return runs


def bench_runs(spec_name: str, seeds: list[int]) -> list[sm.StudyRun]:
    """`python -m studies training-times`' runs of one spec (outputs/bench/<spec>/seed<k>)."""
    out = []
    for seed in seeds:
        path = REPO / "outputs" / "bench" / spec_name / f"seed{seed}"
        if (path / "summary.json").exists():
            out.append(sm.StudyRun(spec_name, seed, path, json.loads((path / "summary.json").read_text())))
    return out


JERK = "RMS joint jerk of the trained policy (rad/s^3)"


def policy_finding(study: str, claim: str, metric: str, key: str, groups: dict, per_run: dict, a: str, b: str):
    """A trained-policy metric (``key`` of `sm.trained_policy_metrics`), b against a, expected lower."""
    values = {label: sm.metric_values(groups[label], per_run, key) for label in (a, b)}
    return judge(study, claim, metric, (a, values[a]), (b, values[b]), "lower")


def reward_findings(runs: list[sm.StudyRun]) -> list[Finding]:
    g = sm.by_label(runs)
    claim = "r1 and r2 learn faster than r3"
    out = [sm.learning_finding("reward", claim, g, a, "r3") for a in ("r1", "r2")]
    per_run = sm.trained_policy_metrics(runs)
    smoother = "r3's control cost gives smoother policies"
    return out + [policy_finding("reward", smoother, JERK, "jerk", g, per_run, a, "r3") for a in ("r1", "r2")]


def reward10_findings(new: list[sm.StudyRun], old: list[sm.StudyRun]) -> list[Finding]:
    """The registered follow-up: seeds 5-9 alone (the confirmatory replication, 5 vs 5), then seeds 0-9 pooled
    (descriptive, 10 vs 10) for learning speed and the trained policies' jerk."""
    claim = "r1 and r2 learn faster than r3"
    replication, pooled = "reward, seeds 5-9 (replication)", "reward, seeds 0-9 (pooled)"
    g_new, g_all = sm.by_label(new), sm.by_label(old + new)
    out = [sm.learning_finding(replication, claim, g_new, a, "r3") for a in ("r1", "r2")]
    out += [sm.learning_finding(pooled, claim, g_all, a, "r3") for a in ("r1", "r2")]
    per_run = sm.trained_policy_metrics(old + new)
    smoother = "r3's control cost gives smoother policies"
    return out + [policy_finding(pooled, smoother, JERK, "jerk", g_all, per_run, a, "r3") for a in ("r1", "r2")]


def anchor_findings(runs: list[sm.StudyRun]) -> list[Finding]:
    """No direction was registered: a difference at p < 0.05 is worded "measured higher/lower", not as a paper
    claim reproduced or contradicted."""
    g = sm.by_label(runs)
    claim = "ROBEL's goal window (no direction registered)"
    rows = [sm.learning_finding("anchor", claim, g, "previous", "measured")]
    per_run = sm.trained_policy_metrics(runs)
    for key, metric in (
        ("peak_joint_speed", "peak joint speed of the trained policy (rad/s, physics rate)"),
        ("over_limit_share", "share of physics steps above 1.1x the joint-speed limit (trained policy)"),
    ):
        rows.append(policy_finding("anchor", claim, metric, key, g, per_run, "previous", "measured"))
    out = []
    for f in rows:
        if f.p is not None and f.p < 0.05 and f.difference is not None:
            f = dataclasses.replace(f, verdict=f"measured {'lower' if f.difference < 0 else 'higher'}")
        out.append(f)
    return out


def action_findings(runs: list[sm.StudyRun]) -> tuple[list[Finding], dict]:
    """The action study's rows (`studies.action`) on the sweep's five modes of valve_npg."""
    from dexspec.schema.loader import load_spec
    from studies.action import action_findings as rows

    specs = {m: load_spec(REPO / "specs" / "valve_npg.yaml", [f"action={m}"]) for m in SWEEPS["action"][2]}
    return rows(runs, specs)


def npg_dapg_findings(study: str, seeds: list[int]) -> tuple[list[Finding], dict]:
    npg, dapg = bench_runs("valve_npg", seeds), bench_runs("valve_dapg", seeds)
    if study == "gentleness":
        per_run = sm.trained_policy_metrics(npg + dapg)
        out = []
        for key, label in sm.GENTLENESS:
            out.append(
                judge(
                    "gentleness",
                    "DAPG's policies are more gentle",
                    f"{label}, trained policy",
                    ("NPG", sm.metric_values(npg, per_run, key)),
                    ("DAPG", sm.metric_values(dapg, per_run, key)),
                    "lower",
                )
            )
        return out, per_run
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.evaluate import evaluate_run, parse_sweep

    curves: dict = {}
    for sweep in ("init_angle=-45deg:45deg:7", "noise=0:0.2:5"):
        name = split_text(sweep)[1]
        for run in npg + dapg:
            if not run.trained:
                continue
            rows = evaluate_run(
                run.path, make_task, 30, [parse_sweep(sweep)], modes=("deterministic",), checkpoint="trained"
            )
            curves.setdefault(name, {})[rel(run.path)] = [(r["value"], r["success_rate"]) for r in rows]
    out = []
    for name, claim, expect in (
        ("init_angle", "DAPG is more robust to the initial valve angle", "higher"),
        ("noise", "DAPG is less robust to observation and action noise", "lower"),
    ):
        auc = {rel(p): sum(s for _, s in c) / len(c) for p, c in curves.get(name, {}).items()}
        out.append(
            judge(
                "robustness",
                claim,
                f"mean success over the {name} sweep (30 rollouts a point)",
                ("NPG", [auc[rel(r.path)] for r in npg if rel(r.path) in auc]),
                ("DAPG", [auc[rel(r.path)] for r in dapg if rel(r.path) in auc]),
                expect,  # pyright: ignore[reportArgumentType]
            )
        )
    return out, curves


def write_study(study: str, findings: list[Finding], runs: list[sm.StudyRun], extra: dict, command: str) -> None:
    out = REPO / "studies" / "results" / study
    out.mkdir(parents=True, exist_ok=True)
    findings = corrected(study, findings)
    commits = sorted({(r.summary.get("code_version") or {}).get("git_commit", "?")[:7] for r in runs})
    if not runs:  # a study without training runs (random actions only): the code that computed it
        from dexspec.runtime.provenance import code_version

        here = code_version()
        commits = [f"{(here.get('git_commit') or '?')[:7]}{' (dirty)' if here.get('git_dirty') else ''}"]
    chance = chance_line(runs) if runs else "Chance level: not applicable (these rows measure motion, not success)."
    record = {
        "command": command,
        "code_versions": commits,
        "chance": chance,
        "findings": [f.to_dict() for f in findings],
        "data": extra,
    }
    text = json.dumps(record, indent=1, default=float) + "\n"
    (out / "findings.json").write_text(text.replace(str(REPO) + "/", ""))  # run folders relative to the repository
    with (out / "runs.csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "config",
                "seed",
                "folder",
                "trained",
                "env_steps_to_trained",
                "hold_env_steps",
                "env_steps",
                "iterations",
                "wall_s",
                "commit",
                "started_at",
            ]
        )
        for r in runs:
            s = r.summary
            w.writerow(
                [
                    r.label,
                    r.seed,
                    rel(r.path),
                    s.get("trained"),
                    s.get("env_steps_to_trained"),
                    (s.get("hold_at") or {}).get("env_steps"),
                    s.get("env_steps"),
                    s.get("iterations"),
                    round(s.get("wall_s") or 0, 1),
                    (s.get("code_version") or {}).get("git_commit", "?")[:7],
                    (s.get("times") or {}).get("started_at"),
                ]
            )
    _, sentence = registration_check(study, [(r.seed, (r.summary.get("times") or {}).get("started_at")) for r in runs])
    page = study_page(study, command, commits, sentence, chance, findings, study_section(out))
    (out / "README.md").write_text(page)
    print(page)


def chance_line(runs: list[sm.StudyRun]) -> str:
    """The chance level beside the success rates: every run measures it from its own starts (summary.json)."""
    chance = [r.summary.get("chance") or {} for r in runs]
    rand = [c["random"]["success"] for c in chance if (c.get("random") or {}).get("success") is not None]
    init = [c["initial"]["success"] for c in chance if (c.get("initial") or {}).get("success") is not None]
    if not rand or not init:
        return "Chance level: not recorded in these runs."
    return (
        f"Chance level (each run's own starts, 100 rollouts): uniform random actions succeed in {min(rand):.2f}-"
        f"{max(rand):.2f}, the initial policy (deterministic) in {min(init):.2f}-{max(init):.2f}, over {len(rand)} "
        "runs."
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m studies",
        description=__doc__,
        epilog="Also: python -m studies training-times | chance-level | claw-limits | same-metrics (each has --help).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("study", choices=[*SWEEPS, *FOLLOW_UPS, "robustness", "gentleness", "readme"])
    parser.add_argument("--seeds", type=int, nargs="+", default=SEEDS)
    parser.add_argument("--jobs", type=int, default=2, help="joblib processes (x sim.threads=1 each)")
    args = parser.parse_args(argv)
    command = "python -m studies " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.study == "readme":
        return readme()
    if args.study in FOLLOW_UPS:
        base, seeds, commit = FOLLOW_UPS[args.study]
        folder = run_follow_up(args.study, seeds, commit, args.jobs)
        runs = read_sweep(base) + read_sweep(args.study)
        build_report([REPO / "outputs" / "studies" / base, folder], REPO / "studies" / "results" / args.study)
        findings, extra = reward10_findings(read_sweep(args.study), read_sweep(base)), {}
    elif args.study in SWEEPS:
        folder = run_sweep(args.study, args.seeds, args.jobs)
        runs = read_sweep(args.study)
        build_report([folder], REPO / "studies" / "results" / args.study)
        extra: dict = {}
        if args.study == "reward":
            findings = reward_findings(runs)
        elif args.study == "action":
            findings, extra = action_findings(runs)
        elif args.study == "anchor":
            findings = anchor_findings(runs)
        else:
            from studies.held_out import sim2real_findings

            findings, extra = sim2real_findings(runs)
    else:
        findings, extra = npg_dapg_findings(args.study, args.seeds)
        runs = bench_runs("valve_npg", args.seeds) + bench_runs("valve_dapg", args.seeds)
    write_study(args.study, findings, runs, extra, command)


STUDY_ORDER = (
    *("reward", "reward10", "action", "sim2real", "robustness", "gentleness", "anchor"),
    *("action-replication", "vibration", "valve-hold", "box-demos", "valve3", "timestep"),  # the round (issue #25)
)
MARK = "<!-- {name}: generated by python -m studies readme -->"


def readme() -> None:
    """studies/results/README.md (index and every verdict) and docs/results.md's two generated blocks (the
    training-times table and the verdict summary), all from the committed study folders."""
    results = REPO / "studies" / "results"
    done = [s for s in STUDY_ORDER if (results / s / "findings.json").exists()]
    rows: list[Finding] = []
    commands = []
    for study in done:
        findings, data, registered = refresh(results / study)  # the study's own page too, from its committed files
        rows += findings
        checked = {True: "yes", False: "**no**", None: "cannot be checked from the data"}[registered]
        commands.append(
            f"| [{study}]({study}/README.md) | `{data['command']}` | {', '.join(data['code_versions'])} | {checked} |"
        )
    missing = [s for s in STUDY_ORDER if s not in done]
    table = markdown_table(rows)
    index = [
        "# The paper's findings on the faithful claw",
        "",
        "Generated by `python -m studies readme` from the study folders. The metrics and the test are those written "
        "in [PREREGISTRATION.md](PREREGISTRATION.md). Registered before its runs: whether the commit that registered "
        "the study precedes the start its first run recorded; runs made before runs recorded their start cannot "
        "show it. Verdict: reproduced or contradicted when the two-sided permutation test gives p < 0.05 "
        "(difference of means over seeds, percentile-bootstrap 95% interval); otherwise not distinguishable at that "
        "many seeds. No correction for the several comparisons of a study was registered for these studies: the "
        "Holm column corrects within the families of studies/registration.py, chosen after the results were read "
        "(post hoc).",
        "",
        "| Study | Command | Code | Registered before its runs |",
        "|---|---|---|---|",
        *commands,
        "",
        table,
        FAMILY_NOTE,
        "",
        (f"Not yet regenerated on the faithful claw: {', '.join(missing)}." if missing else ""),
        "",
        "Training times: [training_times.md](training_times.md) (`python -m studies training-times`). Chance level: "
        "[chance_level.md](chance_level.md) (v0.1 claw).",
        "",
    ]
    (results / "README.md").write_text("\n".join(index))
    page = REPO / "docs" / "results.md"
    text = page.read_text()
    text = _replace_block(text, "verdicts", table)
    times = results / "training_times.md"
    if times.exists():
        text = _replace_block(text, "training-times", times.read_text().split("\n## ")[0].strip() + "\n")
    page.write_text(text)
    print(table)


def _replace_block(text: str, name: str, body: str) -> str:
    """Replace what lies between the block's start and end markers (both must be in docs/results.md)."""
    start, end = MARK.format(name=name), f"<!-- {name}: end -->"
    if start not in text or end not in text:
        raise SystemExit(f"docs/results.md: markers for the {name} block missing ({start} ... {end})")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{start}\n{body}{end}{tail}"
