"""The paper's robustness study on a trained run: success vs initial valve angle, and vs uniform noise.

`dexspec eval RUN_DIR --sweep init_angle=-45deg:45deg:7 --sweep noise=0:0.2:5` loads the run's policy and spec,
and for each sweep value runs the evaluation protocol (deterministic rollouts) on a fresh task. Noise is uniform,
x% of each observation term's and action's range, as in the paper's Fig. "robustness".

The spec must be the one the policy was trained with: an edited ``spec.yaml`` (a looser success threshold turns
0/2 into 2/2) is refused unless the user asks for another spec with ``--spec FILE``, and then the output and
``eval/robustness.json`` say so and ``eval/spec.yaml`` holds the spec evaluated.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import yaml

from dexspec.core.task import TaskFactory
from dexspec.runtime.policy import GaussianMLPPolicy
from dexspec.runtime.run_folder import (
    RunFolder,
    RunFolderError,
    atomic_write_text,
    sha256_text,
    spec_to_yaml,
    writing,
)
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


@dataclass
class LoadedRun:
    """A run's policy and the spec it will be evaluated under (``same_spec``: the one it was trained with)."""

    spec: Spec
    policy: GaussianMLPPolicy
    spec_source: str  # the file (or "SPEC" given on a command line) the spec came from
    spec_sha256: str
    trained_spec_sha256: str
    notes: list[str] = field(default_factory=list)

    @property
    def same_spec(self) -> bool:
        return self.spec_sha256 == self.trained_spec_sha256


def read_spec_file(path: Path) -> Spec:
    """A resolved spec.yaml as a Spec; unreadable, invalid YAML or an invalid spec is one line naming the file."""
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as error:
        raise RunFolderError(f"{path}: cannot read ({getattr(error, 'strerror', None) or error})") from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else str(path)
        raise RunFolderError(f"{where}: not valid YAML ({getattr(error, 'problem', None) or error})") from None
    from pydantic import ValidationError

    try:
        return Spec.model_validate(data)
    except ValidationError as error:
        problems = "; ".join(f"{'.'.join(str(p) for p in e['loc']) or '(top)'}: {e['msg']}" for e in error.errors())
        raise RunFolderError(f"{path}: not a valid resolved spec ({problems})") from None


def open_run(
    run_dir: Path, spec: Spec | Path | None = None, other_spec: bool = False, source: str | None = None
) -> LoadedRun:
    """The run's policy, under its own spec.yaml, or under ``spec`` (a file or a Spec) when given.

    The spec is checked against the checkpoint's ``spec_sha256``: a mismatch is refused unless ``other_spec`` (a
    spec file given explicitly counts as asking for it), and a policy whose sizes do not fit is a one-line error.
    """
    run_dir = Path(run_dir)
    spec_path = run_dir / "spec.yaml"
    if not spec_path.is_file():
        raise RunFolderError(f"{run_dir}: not a run folder (no spec.yaml)")
    if spec is None:
        source, chosen = str(spec_path), read_spec_file(spec_path)
    elif isinstance(spec, Spec):
        source, chosen = source or "SPEC", spec
    else:
        source, chosen, other_spec = str(spec), read_spec_file(Path(spec)), True
    folder = RunFolder(run_dir, list(chosen.reward))
    state = folder.load_checkpoint()
    sha = sha256_text(spec_to_yaml(chosen))
    loaded = LoadedRun(
        chosen, _policy(state["policy"], chosen, folder.checkpoint_path), source, sha, state["spec_sha256"]
    )
    if not loaded.same_spec:
        if not other_spec:
            hint = f"--spec {spec_path}" if spec is None else "--other-spec"
            raise RunFolderError(
                f"{source}: not the spec {folder.checkpoint_path} was trained with (spec_sha256 {sha[:12]}, "
                f"checkpoint {loaded.trained_spec_sha256[:12]}); to use it anyway on purpose, pass {hint}"
            )
        loaded.notes.append(
            f"note: evaluating under {source}, not the spec the policy was trained with "
            f"(spec_sha256 {sha[:12]}, trained {loaded.trained_spec_sha256[:12]})"
        )
    return loaded


def _policy(weights: dict, spec: Spec, checkpoint: Path) -> GaussianMLPPolicy:
    """The network is rebuilt from the checkpoint's own layer shapes, so an edited hidden_sizes cannot break it."""
    try:
        layers = sorted(
            (int(k.split(".")[1]), v.shape)
            for k, v in weights.items()
            if k.startswith("mean_net.") and k.endswith(".weight")
        )
        sizes = [shape[1] for _, shape in layers] + [layers[-1][1][0]]
        act_dim = int(weights["log_std"].shape[0])
        policy = GaussianMLPPolicy(
            sizes[0], act_dim, sizes[1:-1], spec.algorithm.policy.init_log_std, spec.algorithm.policy.min_log_std
        ).to(torch.float64)
        policy.load_state_dict(weights)
    except (KeyError, IndexError, ValueError, RuntimeError) as error:
        reason = " ".join(str(error).split())[:160]
        raise RunFolderError(f"{checkpoint}: the policy in it is not a dexspec Gaussian MLP ({reason})") from None
    return policy


def check_sizes(loaded: LoadedRun, observation_size: int, action_size: int) -> None:
    """A policy and a task that do not fit: one line, before any rollout (never a matmul traceback)."""
    first = loaded.policy.mean_net[0]
    want = (first.in_features, loaded.policy.log_std.shape[0])
    if (observation_size, action_size) != want:
        raise RunFolderError(
            f"{loaded.spec_source}: its task has observation/action sizes {observation_size}/{action_size}, "
            f"the policy expects {want[0]}/{want[1]}"
        )


def load_run(
    run_dir: Path, spec: Spec | Path | None = None, other_spec: bool = False
) -> tuple[Spec, GaussianMLPPolicy]:
    """(spec, policy) of a run; see `open_run` for the checks."""
    loaded = open_run(run_dir, spec, other_spec)
    return loaded.spec, loaded.policy


def evaluate_run(
    run_dir: Path,
    make_task: TaskFactory,
    rollouts: int | None,
    sweeps: list[Sweep],
    seed: int = 0,
    spec_file: Path | None = None,
    loaded: LoadedRun | None = None,
) -> list[dict]:
    """Rows of (sweep, value, success_rate, return_mean); written to RUN_DIR/eval/ as CSV and JSON."""
    loaded = loaded or open_run(run_dir, spec_file)
    spec, policy = loaded.spec, loaded.policy
    n = rollouts or spec.evaluation.rollouts
    task = make_task(spec, n)
    rows: list[dict] = []
    try:
        check_sizes(loaded, task.observation_size, task.action_size)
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
    with writing(out):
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
    summary["evaluated_under"] = {
        "spec": loaded.spec_source,
        "spec_sha256": loaded.spec_sha256,
        "trained_spec_sha256": loaded.trained_spec_sha256,
        "same_spec": loaded.same_spec,
    }
    atomic_write_text(out / "spec.yaml", spec_to_yaml(spec))
    atomic_write_text(out / "robustness.json", json.dumps(summary, indent=2) + "\n")
    return rows


def read_rows(path: Path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))
