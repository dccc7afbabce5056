"""The paper's robustness study on a trained run: success vs initial valve angle, and vs uniform noise.

`dexspec eval RUN_DIR --sweep init_angle=-45deg:45deg:7 --sweep noise=0:0.2:5` loads the run's policy and spec,
and for each sweep value runs the evaluation protocol (deterministic rollouts) on a fresh task. Noise is uniform,
x% of each observation term's and action's range, as in the paper's Fig. "robustness".
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import yaml

from dexspec.core.task import TaskFactory
from dexspec.runtime.policy import GaussianMLPPolicy
from dexspec.runtime.run_folder import RunFolder, RunFolderError, atomic_write_text
from dexspec.runtime.sampler import collect
from dexspec.schema import Spec
from dexspec.schema.units import parse_angle

SWEEPABLE = ("init_angle", "noise")


@dataclass
class Sweep:
    name: str
    values: list[float]


def parse_sweep(text: str) -> Sweep:
    """``name=start:stop:count`` (inclusive, evenly spaced) or ``name=v1,v2,...``; angles accept units."""
    if "=" not in text:
        raise ValueError(f"--sweep '{text}': expected NAME=START:STOP:COUNT or NAME=V1,V2,... ")
    name, spec = text.split("=", 1)
    if name not in SWEEPABLE:
        raise ValueError(f"--sweep '{text}': unknown sweep '{name}'; expected one of: {', '.join(SWEEPABLE)}")
    parse = parse_angle if name == "init_angle" else float
    try:
        if ":" in spec:
            start, stop, count = spec.split(":")
            values = np.linspace(parse(start), parse(stop), int(count)).tolist()
        else:
            values = [parse(v) for v in spec.split(",")]
    except ValueError as error:
        raise ValueError(f"--sweep '{text}': {error}") from None
    return Sweep(name, values)


def load_run(run_dir: Path) -> tuple[Spec, GaussianMLPPolicy]:
    spec_path = run_dir / "spec.yaml"
    if not spec_path.exists():
        raise RunFolderError(f"{run_dir}: not a run folder (no spec.yaml)")
    spec = Spec.model_validate(yaml.safe_load(spec_path.read_text()))
    state = RunFolder(run_dir, list(spec.reward)).load_checkpoint()
    weights = state["policy"]
    obs_dim = weights["mean_net.0.weight"].shape[1]
    act_dim = weights["log_std"].shape[0]
    alg = spec.algorithm
    policy = GaussianMLPPolicy(
        obs_dim, act_dim, alg.policy.hidden_sizes, alg.policy.init_log_std, alg.policy.min_log_std
    ).to(torch.float64)
    policy.load_state_dict(weights)
    return spec, policy


def evaluate_run(
    run_dir: Path, make_task: TaskFactory, rollouts: int | None, sweeps: list[Sweep], seed: int = 0
) -> list[dict]:
    """Rows of (sweep, value, success_rate, return_mean); written to RUN_DIR/eval/ as CSV and JSON."""
    spec, policy = load_run(run_dir)
    n = rollouts or spec.evaluation.rollouts
    task = make_task(spec, n)
    rows: list[dict] = []
    try:
        # Without sweeps: one plain evaluation under the spec's own conditions.
        plan = [(s.name, s.values) for s in sweeps] or [("none", [float("nan")])]
        for name, values in plan:
            for value in values:
                init_angle = value if name == "init_angle" else None
                noise = value if name == "noise" else 0.0
                task.set_noise(
                    observation=noise if name == "noise" else spec.observation.noise,
                    action=noise if name == "noise" else spec.action.noise,
                )
                ro = collect(
                    task,
                    policy,
                    n,
                    spec.algorithm.horizon,
                    seed=seed * 1_000_003 + len(rows),
                    deterministic=True,
                    generator=torch.Generator().manual_seed(seed),
                    init_angle=init_angle,
                )
                rows.append(
                    {
                        "sweep": name,
                        "value": value,
                        "rollouts": n,
                        "success_rate": float(ro.success.mean()),
                        "return_mean": float(ro.returns.mean()),
                    }
                )
    finally:
        task.close()
    out = run_dir / "eval"
    out.mkdir(exist_ok=True)
    lines = ["sweep,value,rollouts,success_rate,return_mean"]
    lines += [
        f"{r['sweep']},{r['value']:.6g},{r['rollouts']},{r['success_rate']:.4f},{r['return_mean']:.6g}" for r in rows
    ]
    atomic_write_text(out / "robustness.csv", "\n".join(lines) + "\n")
    summary = {
        name: {
            "values": [r["value"] for r in rows if r["sweep"] == name],
            "success_rate": [r["success_rate"] for r in rows if r["sweep"] == name],
        }
        for name in dict.fromkeys(r["sweep"] for r in rows)
    }
    atomic_write_text(out / "robustness.json", json.dumps(summary, indent=2) + "\n")
    return rows


def read_rows(path: Path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))
