"""Wall time of `dexspec validate specs/valve_dapg.yaml` as a user runs it, against a bare interpreter start.

Both are started the same way (a fresh subprocess of this Python), so the ratio says how much the spec language
adds on top of starting Python on this machine. Target: under 1.5 s wall. Prints one JSON object.

    python bench/bench_validate.py [--repeats 5] [--spec specs/valve_dapg.yaml]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
VALIDATE = "import sys; from dexspec.cli import main; sys.argv = ['dexspec', 'validate', sys.argv[1]]; main()"


def wall(cmd: list[str], expect_rc: int = 0) -> tuple[float, float]:
    """(wall seconds, CPU seconds user+sys) of one run; CPU time says what the command costs when the machine is
    shared and the wall time is inflated by other processes."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != expect_rc:
        raise SystemExit(f"{' '.join(cmd)} exited {proc.returncode}:\n{proc.stdout}{proc.stderr}")
    return elapsed, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--spec", default="specs/valve_dapg.yaml")
    args = parser.parse_args()
    validate_cmd = [sys.executable, "-c", VALIDATE, args.spec]
    baseline_cmd = [sys.executable, "-c", "pass"]
    wall(validate_cmd)  # warm the file cache and .pyc files; not counted
    validate, baseline = [], []
    for _ in range(args.repeats):  # interleaved, so a load spike hits both
        baseline.append(wall(baseline_cmd))
        validate.append(wall(validate_cmd))
    med_v, med_b = statistics.median(w for w, _ in validate), statistics.median(w for w, _ in baseline)
    cpu_v, cpu_b = statistics.median(c for _, c in validate), statistics.median(c for _, c in baseline)
    print(
        json.dumps(
            {
                "command": f"dexspec validate {args.spec}",
                "repeats": args.repeats,
                "load_average_1min": round(os.getloadavg()[0], 2),
                "validate_median_s": round(med_v, 3),
                "validate_runs_s": [round(w, 3) for w, _ in validate],
                "validate_cpu_median_s": round(cpu_v, 3),
                "python_pass_median_s": round(med_b, 3),
                "python_pass_cpu_median_s": round(cpu_b, 3),
                "ratio_vs_python_pass": round(med_v / med_b, 2),
                "target_s": 1.5,
                "meets_target": med_v < 1.5,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
