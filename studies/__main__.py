"""``python -m studies COMMAND [ARGS]``: one entry point for every study and the harness around them.

    python -m studies reward | reward10 | action | sim2real | anchor | robustness | gentleness | readme
    python -m studies training-times [--specs ...] [--seeds ...]
    python -m studies chance-level [--seeds N]
    python -m studies claw-limits [--goal-anchor measured]
    python -m studies same-metrics RUN_A RUN_B [RUN_A2 RUN_B2 ...]
    python -m studies round --queue | --judge   # the round of issue #25's checks, at one code version

The tools are imported only when asked for; every other command goes to `studies.findings`, whose parser names
the studies (and records the command line it was given in each study's folder).
"""

from __future__ import annotations

import importlib
import sys

TOOLS = {  # command -> module whose main(argv) runs it
    "training-times": "studies.training_times",
    "chance-level": "studies.chance_level",
    "claw-limits": "studies.claw_limits",
    "same-metrics": "studies.same_metrics",
    "round": "studies.round",
}


def main(argv: list[str]) -> int:
    """Dispatch ``argv`` (without the program name); the exit code of the command, 2 for an unknown one."""
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    command, rest = argv[0], argv[1:]
    if command in TOOLS:
        return int(importlib.import_module(TOOLS[command]).main(rest) or 0)
    from studies.findings import main as findings_main

    findings_main(argv)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
