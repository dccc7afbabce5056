"""Benchmark of the batched simulated task vs a raw `mujoco.rollout` baseline (same model, threads, process).

Usage: python bench/bench_sim.py [SPEC ...] [--envs 150] [--steps 40] [--threads 2] [--json OUT.json]
Prints control steps/s of: mujoco.rollout (open loop), the batched task with random actions, and with a torch
64x64 tanh MLP in the loop, the ratios to the baseline (target: policy ratio >= 0.8), and the reset time.
Same measurement as `dexspec bench`; run it on an otherwise idle machine, the figures are ratios for a reason.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("specs", nargs="*", default=[str(ROOT / "specs" / "valve_npg.yaml")])
    parser.add_argument("--envs", type=int, default=150)
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None, help="also write the results here")
    args = parser.parse_args(argv)

    from dexspec.cli.sim_cmds import _mlp_factory
    from dexspec.compile.bench import run
    from dexspec.schema.loader import load_spec

    results = []
    for path in args.specs:
        spec = load_spec(path, require_demos=False)
        r = run(spec, args.envs, args.steps, args.threads, _mlp_factory())
        results.append(r)
        print(
            f"{r['spec']:<20} rollout {r['rollout_steps_per_s']:8.0f}/s  random {r['random_steps_per_s']:8.0f}/s "
            f"({r['random_ratio']:.2f})  mlp {r['policy_steps_per_s']:8.0f}/s ({r['policy_ratio']:.2f})  "
            f"reset {r['reset_ms']:.2f} ms"
        )
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
