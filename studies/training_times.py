"""The paper's "training times" table, measured: env steps, wall time and robot-hours to the paper's criterion, to a
confirmed "trained" and to a confirmed "hold", over seeds, with an independent re-check of every trained policy.

    python -m studies training-times --seeds 0 1 2 --out studies/results/training_times.md
    python -m studies training-times --specs valve_npg --seeds 0          # one run, about 5 minutes on 2 cores

Each (spec, seed) trains with ``evaluation.stop_on=hold``: past the confirmed "trained" point (whose policy the
trainer keeps in checkpoints/trained.pt) until the hold is confirmed too, or the iteration budget ends ("not
reached"). Then the trained policy runs 100 fresh deterministic rollouts from the spec's starts on seeds disjoint
from training, evaluation and confirmation (`dexspec eval --checkpoint trained`'s protocol): the project's claim is
that every run it calls trained succeeds in at least 90% of them. Robot-hours are simulated steps x control period +
evaluation and confirmation rollouts, i.e. what the same sample count would cost on the real claw. Runs go to
outputs/bench/<spec>/seed<k>; a finished run is reused unless --fresh.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import time
from pathlib import Path

from dexspec.launch.tasks import make_task
from dexspec.runtime.evaluate import evaluate_run
from dexspec.runtime.trainer import train
from dexspec.schema.loader import load_spec

ROOT = Path(__file__).resolve().parents[1]
# The paper's hours to its criterion (Fig. "training times"); the specs it has no figure for print "-".
PAPER_HOURS: dict[str, float | None] = {
    "valve_npg": 7.4,
    "valve_dapg": 3.0,
    "valve_dapg_wide": None,
    "foam_valve_npg": None,
    "box_npg": 4.1,
    "box_dapg": 1.5,
    "door_npg": 15.6,
    "allegro_valve_npg": None,
}
ROWS = [
    ("Valve", "valve_npg", "valve_dapg"),
    ("Valve, starts in [-45, 45] deg", None, "valve_dapg_wide"),
    ("Foam valve", "foam_valve_npg", None),
    ("Box", "box_npg", "box_dapg"),
    ("Door (Sawyer + D'Claw)", "door_npg", None),
    ("Valve, Allegro hand", "allegro_valve_npg", None),
    # issue #24's tasks, YAML + MJCF only (docs/your_own_task.md); not in the default --specs
    ("Slider (MJCF object), goal +2 cm", "slider_npg", None),
    ("Valve, random goal in [-90, 90] deg", "valve_random_goal_npg", None),
]
BEFORE = ROOT / "studies" / "results" / "training_times_before_claw.json"  # the same table on the v0.1 claw (c9e5396)
RECHECK_ROLLOUTS = 100
RECHECK_SEED = 7  # `dexspec eval --seed`: an evaluation seed of its own, disjoint from the confirmations


RUNS = ROOT / "outputs" / "bench"  # --runs: where the run folders go (another folder for a variant of every spec)


def run_one(spec_name: str, seed: int, fresh: bool, overrides: list[str]) -> dict:
    run_dir = RUNS / spec_name / f"seed{seed}"
    summary_path = run_dir / "summary.json"
    if not fresh and summary_path.exists():
        summary = json.loads(summary_path.read_text())
        if summary.get("finished"):
            return summary
    shutil.rmtree(run_dir, ignore_errors=True)
    spec = load_spec(ROOT / "specs" / f"{spec_name}.yaml", [f"seed={seed}", "++evaluation.stop_on=hold", *overrides])
    start = time.perf_counter()
    summary = train(spec, run_dir, make_task, quiet=True)
    summary["recheck"] = recheck(run_dir) if summary["trained"] else None
    summary_path.write_text(json.dumps(summary, indent=2) + "\n")
    paper = summary["paper_criterion_at"] or {}
    hold = summary["hold_at"] or {}
    print(
        f"{spec_name} seed {seed}: paper={paper.get('env_steps')} trained={summary['env_steps_to_trained']} "
        f"hold={hold.get('env_steps')} recheck={(summary['recheck'] or {}).get('success_rate')} "
        f"wall={time.perf_counter() - start:.0f}s",
        flush=True,
    )
    return summary


def finished(spec_name: str, seed: int) -> dict | None:
    """The finished run of (spec, seed) under outputs/bench (or --runs), or None."""
    path = RUNS / spec_name / f"seed{seed}" / "summary.json"
    summary = json.loads(path.read_text()) if path.exists() else None
    return summary if summary and summary.get("finished") else None


def recheck(run_dir: Path) -> dict:
    """100 fresh deterministic rollouts of the policy confirmed as trained."""
    (row,) = evaluate_run(
        run_dir, make_task, RECHECK_ROLLOUTS, [], seed=RECHECK_SEED, modes=("deterministic",), checkpoint="trained"
    )
    return {k: row[k] for k in ("rollouts", "success_rate", "success_low", "success_high", "hold_rate")}


def median_spread(values: list[float | None]) -> str:
    done = [v for v in values if v is not None]
    if not done:
        return "not reached"
    med = statistics.median(done)
    text = f"{med:.3g} [{min(done):.3g}-{max(done):.3g}]"
    return text + (f" ({len(done)}/{len(values)} reached)" if len(done) < len(values) else "")


def _get(summary: dict, key: str) -> float | None:
    value: object = summary
    for part in key.split("."):
        value = value.get(part) if isinstance(value, dict) else None
    return value  # type: ignore[return-value]


def _chance(chance: list[tuple[float, float]]) -> str:
    """Median success of the random and of the initial policy over the runs that measured both."""
    if not chance:
        return "-"
    return f"{statistics.median(c[0] for c in chance):.2f} / {statistics.median(c[1] for c in chance):.2f}"


def _ratio(results: dict, dapg: str, npg: str, key: str) -> str:
    a = [v for v in (_get(r, key) for r in results.get(dapg, [])) if v is not None]
    b = [v for v in (_get(r, key) for r in results.get(npg, [])) if v is not None]
    return f"{statistics.median(a) / statistics.median(b):.2f}x" if a and b else "n/a"


def table(results: dict, seeds: list[int]) -> str:
    lines = [
        "| Task | Algorithm | paper criterion | env steps to paper criterion | trained | env steps to trained "
        "| wall s to trained | robot-hours to trained | hold | env steps to hold | re-check (100 fresh, det.) "
        "| chance (random / initial) | paper hours |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for task, npg_name, dapg_name in ROWS:
        for alg, name in (("TNPG (scratch)", npg_name), ("DAPG", dapg_name)):
            if name is None or name not in results:
                continue
            runs = results[name]
            n = len(runs)
            rechecks = [r["recheck"]["success_rate"] for r in runs if r.get("recheck")]
            chance = [
                (random, initial)
                for r in runs
                if (random := _get(r, "chance.random.success")) is not None
                and (initial := _get(r, "chance.initial.success")) is not None
            ]  # runs that measured both (a run made before the chance level existed has neither)
            lines.append(
                f"| {task} | {alg} | {sum(r['paper_criterion_at'] is not None for r in runs)}/{n} "
                f"| {median_spread([_get(r, 'paper_criterion_at.env_steps') for r in runs])} "
                f"| {sum(r['trained'] for r in runs)}/{n} | {median_spread([r['env_steps_to_trained'] for r in runs])} "
                f"| {median_spread([r['wall_s_to_trained'] for r in runs])} "
                f"| {median_spread([r['robot_hours_to_trained'] for r in runs])} "
                f"| {sum(r['hold_at'] is not None for r in runs)}/{n} "
                f"| {median_spread([_get(r, 'hold_at.env_steps') for r in runs])} "
                f"| {'min ' + format(min(rechecks), '.2f') if rechecks else '-'} "
                f"| {_chance(chance)} "
                f"| {PAPER_HOURS.get(name) or '-'} |"
            )
    ratios = []
    for task, npg_name, dapg_name in ROWS:
        if dapg_name in results and npg_name in results:
            ratios.append(
                f"{task}: DAPG/NPG env steps {_ratio(results, dapg_name, npg_name, 'paper_criterion_at.env_steps')} "
                f"at the paper criterion, {_ratio(results, dapg_name, npg_name, 'env_steps_to_trained')} at trained, "
                f"{_ratio(results, dapg_name, npg_name, 'hold_at.env_steps')} at hold"
            )
    note = (
        f"\nMedian [min-max] over seeds {seeds}; `python -m studies training-times` on this machine (2 cores). "
        "Paper criterion: first 10/10 evaluation. Trained / hold: confirmed on 100 fresh rollouts (Wilson 95% lower "
        "bound >= 0.9). Re-check: the trained policy's lowest success rate over seeds on another 100 fresh "
        "deterministic rollouts. Robot-hours = env steps x control period (+ evaluation and confirmation "
        "rollouts), simulated. "
        + "Code: "
        + "; ".join(
            f"{name} {', '.join(sorted({(r.get('code_version') or {}).get('git_commit', '?')[:7] for r in runs}))}"
            for name, runs in results.items()
        )
        + ".\n"
    )
    return (
        "\n".join(lines)
        + "\n"
        + ("\n" + "\n".join(f"- {r}" for r in ratios) + "\n" if ratios else "")
        + note
        + before_after(results)
    )


def before_after(results: dict) -> str:
    """What the faithful claw changed: env steps to trained, median over seeds, v0.1 claw vs this one."""
    if not BEFORE.exists():
        return ""
    before = json.loads(BEFORE.read_text())
    lines = [
        "",
        "## Before and after the faithful claw",
        "",
        "Env steps to confirmed trained, median [min-max] (trained k/n). Before: the v0.1 claw (stiffer, wider joint "
        "ranges, no joint speed limit; `training_times_before_claw.md`, code c9e5396). After: this table.",
        "",
        "| Spec | before | after |",
        "|---|---|---|",
    ]
    for name in PAPER_HOURS:
        if name in before or name in results:
            cells = []
            for runs in (before.get(name, []), results.get(name, [])):
                k = sum(r["trained"] for r in runs)
                cells.append(
                    f"{median_spread([r['env_steps_to_trained'] for r in runs])} ({k}/{len(runs)})" if runs else "-"
                )
            lines.append(f"| {name} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    global RUNS  # noqa: PLW0603  (a script's one setting)
    parser = argparse.ArgumentParser(
        prog="python -m studies training-times",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--specs", nargs="+", default=list(PAPER_HOURS))
    parser.add_argument("--out", type=Path, default=ROOT / "studies" / "results" / "training_times.md")
    parser.add_argument("--fresh", action="store_true", help="retrain even if a finished run exists")
    parser.add_argument(
        "--report-only", action="store_true", help="tabulate the finished runs only; train nothing (missing: listed)"
    )
    parser.add_argument("--runs", type=Path, default=None, help="folder of the run folders (default outputs/bench)")
    parser.add_argument("--no-before-after", action="store_true", help="leave out the v0.1-claw comparison")
    parser.add_argument("overrides", nargs="*", help="spec overrides for every run (e.g. algorithm.iterations=5)")
    args = parser.parse_args(argv)
    RUNS = args.runs.absolute() if args.runs else RUNS

    if args.report_only:
        results = {name: [r for r in (finished(name, s) for s in args.seeds) if r] for name in args.specs}
        missing = [f"{n} seed {s}" for n in args.specs for s in args.seeds if not finished(n, s)]
        results = {n: runs for n, runs in results.items() if runs}
    else:
        results = {name: [run_one(name, s, args.fresh, args.overrides) for s in args.seeds] for name in args.specs}
        missing = []
    text = table(results, args.seeds)
    if args.no_before_after:
        text = text.split("\n## Before and after")[0] + "\n"
    if missing:
        text += "\nNot run (no finished run folder when the table was made): " + ", ".join(missing) + ".\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    # committed: paths relative to the repository (a run records its demo files where its clone lay)
    record = re.sub(r'"[^"]*/(specs/demos/[^"]+)"', r'"\1"', json.dumps(results, indent=2) + "\n")
    (args.out.with_suffix(".json")).write_text(record.replace(str(ROOT) + "/", ""))
    print(text)
