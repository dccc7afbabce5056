"""`dexspec eval`: the confirmation protocol on a trained run, and the paper's robustness study.

`dexspec eval RUN_DIR` runs ``evaluation.confirm_rollouts`` fresh rollouts from the spec's start distribution with
the deterministic and the stochastic policy (seeds disjoint from training, `runtime/confirm.py`) and reports the
success and hold rates with Wilson 95% intervals and the task metrics with bootstrap 95% intervals.
`--sweep init_angle=-45deg:45deg:7 --sweep noise=0:0.2:5` does the same per sweep value. Every rollout of an
init-angle sweep gets its own start, the swept angle plus the spec's start spread (or the reset servo's tolerance):
from one fixed start a deterministic policy in deterministic physics is one trajectory n times, and its "rate" can
only be 0 or 1. Noise is uniform, x% of each observation term's and action's range, as in the paper's Fig.
"robustness".
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import yaml

from dexspec.core.task import TaskFactory
from dexspec.runtime.confirm import mean_ci, run_confirmation
from dexspec.runtime.policy import GaussianMLPPolicy
from dexspec.runtime.run_folder import RunFolder, RunFolderError, atomic_write_text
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


CHECKPOINTS = ("latest", "trained", "hold")


def load_run(run_dir: Path, checkpoint: str = "latest") -> tuple[Spec, GaussianMLPPolicy]:
    """The run's spec and a policy: the latest, or the one confirmed as trained / holding (checkpoints/NAME.pt)."""
    spec_path = run_dir / "spec.yaml"
    if not spec_path.exists():
        raise RunFolderError(f"{run_dir}: not a run folder (no spec.yaml)")
    spec = Spec.model_validate(yaml.safe_load(spec_path.read_text()))
    folder = RunFolder(run_dir, list(spec.reward))
    if checkpoint == "latest":
        state = folder.load_checkpoint()
    else:
        path = folder.checkpoints / f"{checkpoint}.pt"
        if checkpoint not in CHECKPOINTS or not path.exists():
            raise RunFolderError(
                f"{path}: no such checkpoint (the run never reached '{checkpoint}'?); "
                f"expected one of {', '.join(CHECKPOINTS)}"
            )
        state = torch.load(path, map_location="cpu", weights_only=False)
    weights = state["policy"]
    obs_dim = weights["mean_net.0.weight"].shape[1]
    act_dim = weights["log_std"].shape[0]
    alg = spec.algorithm
    policy = GaussianMLPPolicy(
        obs_dim, act_dim, alg.policy.hidden_sizes, alg.policy.init_log_std, alg.policy.min_log_std
    ).to(torch.float64)
    policy.load_state_dict(weights)
    return spec, policy


MODES = {"deterministic": True, "stochastic": False}
RESET_TOLERANCE = math.radians(3.0)  # the stations' reset servo leaves the object within this of its target
EVAL_SEED_OFFSET = 60_000  # confirmation seeds of iteration 0 + this: no training run reaches 60,000 iterations


def start_jitter(spec: Spec) -> tuple[float, float]:
    """Offsets around a swept start angle: the spec's start range about its centre, or the reset servo's tolerance
    where the spec starts from one angle. A deterministic policy from one fixed start is one trajectory n times."""
    low, high = float(spec.object.initial_angle.low), float(spec.object.initial_angle.high)
    if high - low > 1e-9:
        centre = 0.5 * (low + high)
        return low - centre, high - centre
    return -RESET_TOLERANCE, RESET_TOLERANCE


def evaluate_run(
    run_dir: Path,
    make_task: TaskFactory,
    rollouts: int | None,
    sweeps: list[Sweep],
    seed: int = 0,
    modes: tuple[str, ...] = ("deterministic", "stochastic"),
    checkpoint: str = "latest",
) -> list[dict]:
    """The confirmation protocol on a trained run, per condition and policy mode; rows written to RUN_DIR/eval/.

    Without sweeps: ``evaluation.confirm_rollouts`` fresh rollouts from the spec's starts. Each row holds the success
    and hold rates with Wilson 95% intervals and the mean task metrics with bootstrap 95% intervals."""
    spec, policy = load_run(run_dir, checkpoint)
    n = rollouts or spec.evaluation.confirm_rollouts
    task = make_task(spec, n)
    jitter = start_jitter(spec)
    rows: list[dict] = []
    try:
        plan = [(s.name, s.values) for s in sweeps] or [("none", [float("nan")])]
        for name, values in plan:
            for value in values:
                task.set_noise(
                    observation=value if name == "noise" else spec.observation.noise,
                    action=value if name == "noise" else spec.action.noise,
                )
                for mode in modes:
                    offset = EVAL_SEED_OFFSET + seed * 1000 + len(rows)
                    starts = None
                    if name == "init_angle":  # every rollout its own start around the swept angle
                        starts = value + np.random.default_rng(offset).uniform(*jitter, size=n)
                    result, ro = run_confirmation(
                        task, policy, spec, 0, MODES[mode], rollouts=n, seed_offset=offset, init_angle=starts
                    )
                    rows.append(_row(name, value, mode, result, ro))
    finally:
        task.close()
    _write(run_dir / "eval", rows)
    return rows


def _row(name: str, value: float, mode: str, result, ro) -> dict:
    row = {
        "sweep": name,
        "value": value,
        "mode": mode,
        "rollouts": result.rollouts,
        "success_rate": result.success,
        "success_low": result.success_low,
        "success_high": result.success_high,
        "hold_rate": result.hold,
        "hold_low": result.hold_low,
        "hold_high": result.hold_high,
        "return_mean": float(ro.returns.mean()),
    }
    for metric in CONTINUOUS:
        if metric in ro.metrics:
            mean, low, high = mean_ci(ro.metrics[metric])
            row.update({metric: mean, f"{metric}_low": low, f"{metric}_high": high})
    return row


CONTINUOUS = ("final_error", "min_error", "final_opening", "max_opening", "time_to_success", "peak_object_speed")


def _write(out: Path, rows: list[dict]) -> None:
    out.mkdir(exist_ok=True)
    columns = list(dict.fromkeys(k for r in rows for k in r))
    lines = [",".join(columns)]
    lines += [",".join(_cell(r.get(c)) for c in columns) for r in rows]
    atomic_write_text(out / "robustness.csv", "\n".join(lines) + "\n")
    summary: dict[str, dict] = {}
    for r in rows:
        entry = summary.setdefault(r["sweep"], {}).setdefault(r["mode"], {"values": [], "success_rate": []})
        entry["values"].append(r["value"])
        entry["success_rate"].append(r["success_rate"])
        for key in ("success_low", "success_high", "hold_rate", "hold_low", "hold_high"):
            entry.setdefault(key, []).append(r[key])
    atomic_write_text(out / "robustness.json", json.dumps(summary, indent=2) + "\n")


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def read_rows(path: Path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))
