"""The paper's "training times" table, measured: env steps, wall time and robot-hours to 10/10, over seeds.

    python bench/training_times.py --seeds 0 1 2 --out docs/results/training_times.md

Each (spec, seed) trains to the paper's criterion (first evaluation with every deterministic rollout successful)
or its iteration budget; robot-hours are simulated steps x control period + resets, i.e. what the same sample count
would cost on the real claw. Runs go to outputs/bench/<spec>/seed<k>; a finished run is reused unless --fresh.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import time
from pathlib import Path

from dexspec.runtime.trainer import train
from dexspec.schema.loader import load_spec

ROOT = Path(__file__).resolve().parents[1]
PAPER_HOURS = {"valve_npg": 7.4, "valve_dapg": 3.0, "box_npg": 4.1, "box_dapg": 1.5, "door_npg": 15.6}
ROWS = [("Valve", "valve_npg", "valve_dapg"), ("Box", "box_npg", "box_dapg"), ("Door", "door_npg", None)]


def run_one(spec_name: str, seed: int, fresh: bool, overrides: list[str]) -> dict:
    run_dir = ROOT / "outputs" / "bench" / spec_name / f"seed{seed}"
    summary_path = run_dir / "summary.json"
    if not fresh and summary_path.exists():
        summary = json.loads(summary_path.read_text())
        if summary.get("finished"):
            return summary
    shutil.rmtree(run_dir, ignore_errors=True)
    spec = load_spec(ROOT / "specs" / f"{spec_name}.yaml", [f"seed={seed}", *overrides])
    start = time.perf_counter()
    summary = train(spec, run_dir, quiet=True)
    print(
        f"{spec_name} seed {seed}: trained={summary['trained']} iteration={summary['iteration_trained']} "
        f"steps={summary['env_steps_to_trained']} wall={time.perf_counter() - start:.0f}s",
        flush=True,
    )
    return summary


def median_spread(values: list[float | None]) -> str:
    done = [v for v in values if v is not None]
    if not done:
        return "not trained"
    med = statistics.median(done)
    text = f"{med:.3g} [{min(done):.3g}-{max(done):.3g}]"
    return text + (f" ({len(done)}/{len(values)} trained)" if len(done) < len(values) else "")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--specs", nargs="+", default=list(PAPER_HOURS))
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "results" / "training_times.md")
    parser.add_argument("--fresh", action="store_true", help="retrain even if a finished run exists")
    args = parser.parse_args()

    results = {name: [run_one(name, s, args.fresh, []) for s in args.seeds] for name in args.specs}
    lines = [
        "| Task | Algorithm | trained | env steps to 10/10 | wall s to 10/10 | robot-hours to 10/10 | paper hours |",
        "|---|---|---|---|---|---|---|",
    ]
    for task, npg_name, dapg_name in ROWS:
        for alg, name in (("TNPG (scratch)", npg_name), ("DAPG", dapg_name)):
            if name is None or name not in results:
                continue
            runs = results[name]
            lines.append(
                f"| {task} | {alg} | {sum(r['trained'] for r in runs)}/{len(runs)} "
                f"| {median_spread([r['env_steps_to_trained'] for r in runs])} "
                f"| {median_spread([r['wall_s_to_trained'] for r in runs])} "
                f"| {median_spread([r['robot_hours_to_trained'] for r in runs])} | {PAPER_HOURS[name]} |"
            )
    note = (
        f"\nMedian [min-max] over seeds {args.seeds}; `python bench/training_times.py` on this machine "
        "(2 cores). Robot-hours = env steps x control period (+ evaluation rollouts), simulated.\n"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n" + note)
    (args.out.with_suffix(".json")).write_text(json.dumps(results, indent=2) + "\n")
    print("\n".join(lines) + note)


if __name__ == "__main__":
    main()
