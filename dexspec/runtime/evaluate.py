"""`dexspec eval`: the confirmation protocol on a trained run, and the paper's robustness study.

`dexspec eval RUN_DIR` runs ``evaluation.confirm_rollouts`` fresh rollouts from the spec's start distribution with
the deterministic and the stochastic policy (seeds disjoint from training, `runtime/confirm.py`) and reports the
success and hold rates with Wilson 95% intervals and the task metrics with bootstrap 95% intervals.
`--sweep init_angle=-45deg:45deg:7 --sweep noise=0:0.2:5` does the same per sweep value. Every rollout of an
init-angle sweep gets its own start, the swept angle plus the spec's start spread (or the reset servo's tolerance):
from one fixed start a deterministic policy in deterministic physics is one trajectory n times, and its "rate" can
only be 0 or 1. Noise is uniform, x% of each observation term's and action's range, as in the paper's Fig.
"robustness".

The spec must be the one the policy was trained with: an edited ``spec.yaml`` (a looser success threshold turns
0/2 into 2/2) is refused unless the user asks for another spec with ``--spec FILE``, and then the output and
``eval/robustness.json`` say so and ``eval/spec.yaml`` holds the spec evaluated.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dexspec.core.safe_files import real_dir
from dexspec.core.task import TaskFactory
from dexspec.runtime import provenance
from dexspec.runtime.confirm import mean_ci, run_confirmation
from dexspec.runtime.policy import GaussianMLPPolicy
from dexspec.runtime.progress import EpisodeLines
from dexspec.runtime.run_folder import (
    RunFolder,
    RunFolderError,
    atomic_write_text,
    load_policy_weights,
    refuse_links,
    sha256_text,
    spec_to_yaml,
    writing,
)
from dexspec.schema import Spec
from dexspec.schema.json_text import dumps as strict_json
from dexspec.schema.overrides import split_text
from dexspec.schema.run_spec import RUN_SPEC, RunSpecError, read_run_spec, run_spec_text
from dexspec.schema.units import parse_angle

SWEEPABLE = ("init_angle", "noise")


@dataclass
class Sweep:
    name: str
    values: list[float]


def parse_sweep(text: str) -> Sweep:
    """``name=start:stop:count`` (inclusive, evenly spaced) or ``name=v1,v2,...``; angles accept units."""
    prefix, key, spec = split_text(text)  # split as an override is, though its values are not Hydra's grammar
    if spec is None:
        raise ValueError(f"--sweep '{text}': expected NAME=START:STOP:COUNT or NAME=V1,V2,... ")
    name = prefix + key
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
    """A run's resolved spec.yaml as a Spec (`dexspec.schema.run_spec.read_run_spec`: unversioned is format 1 and
    migrated); unreadable, invalid YAML, a newer format or an invalid spec is one line naming the file."""
    try:
        return read_run_spec(path)
    except RunSpecError as error:
        raise RunFolderError(str(error)) from None


def open_run(
    run_dir: Path,
    spec: Spec | Path | None = None,
    other_spec: bool = False,
    source: str | None = None,
    checkpoint: str = "latest",
) -> LoadedRun:
    """The run's policy (the latest, or the one confirmed as trained / holding: ``checkpoints/NAME.pt``), under its
    own spec.yaml, or under ``spec`` (a file or a Spec) when given.

    The spec is checked against the checkpoint's ``spec_sha256``: a mismatch is refused unless ``other_spec`` (a
    spec file given explicitly counts as asking for it), and a policy whose sizes do not fit is a one-line error.
    """
    if checkpoint not in CHECKPOINTS:
        raise RunFolderError(f"--checkpoint {checkpoint}: expected one of {', '.join(CHECKPOINTS)}")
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
    state = folder.load_checkpoint()  # the run's own record of the spec it trained under
    weights, weights_path = state["policy"], folder.checkpoint_path
    if checkpoint != "latest":
        weights_path = folder.checkpoints / f"{checkpoint}.pt"
        weights = load_policy_weights(weights_path)
    sha = sha256_text(spec_to_yaml(chosen))
    loaded = LoadedRun(chosen, _policy(weights, chosen, weights_path), source, sha, state["spec_sha256"])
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
    loaded.notes += drift_notes(run_dir, chosen)
    return loaded


def drift_notes(run_dir: Path, spec: Spec) -> list[str]:
    """One line per thing that changed since the run trained: the dexspec version or code commit, a demo file.

    A policy evaluated by other code, or a spec whose demos were regenerated, is not quite the experiment that was
    run; the numbers may still be right, but the user should know (config drift)."""
    try:
        summary = json.loads((Path(run_dir) / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    notes = []
    then, now = summary.get("code_version") or {}, provenance.code_version()
    if then and (then.get("version"), then.get("git_commit")) != (now["version"], now["git_commit"]):
        notes.append(
            f"note: trained by dexspec {then.get('version')} (commit {str(then.get('git_commit'))[:12]}), evaluated "
            f"by {now['version']} (commit {str(now['git_commit'])[:12]})"
        )
    trained_demos = summary.get("demo_files") or {}
    for path, digest in provenance.demo_files(spec).items():
        if path in trained_demos and trained_demos[path] != digest:
            notes.append(f"note: the demo file {path} changed since the run trained (sha256 {digest[:12]})")
    return notes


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
        policy = GaussianMLPPolicy(  # in the dtype it was trained in (algorithm.dtype), to act as it did in training
            sizes[0],
            act_dim,
            sizes[1:-1],
            spec.algorithm.policy.init_log_std,
            spec.algorithm.policy.min_log_std,
            dtype=weights["log_std"].dtype,
        )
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


MODES = {"deterministic": True, "stochastic": False}
RESET_TOLERANCE = math.radians(3.0)  # the stations' reset servo leaves the object within this of its target
EVAL_SEED_OFFSET = 60_000  # confirmation seeds of iteration 0 + this: no training run reaches 60,000 iterations


def start_jitter(spec: Spec) -> tuple[float, float]:
    """Offsets around a swept start angle: the spec's start range about its centre, or the reset servo's tolerance
    where the spec starts from one angle. A deterministic policy from one fixed start is one trajectory n times."""
    start = spec.object.initial_state  # the state joint's start range in its unit (a slide's: metres)
    low, high = float(start.low), float(start.high)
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
    loaded: LoadedRun | None = None,
    out_dir: Path | None = None,
    progress: bool = False,
) -> list[dict]:
    """The confirmation protocol on a trained run, per condition and policy mode; rows written to RUN_DIR/eval/
    (or ``out_dir``: a study of several evaluations keeps each, and `dexspec eval`'s own results, apart).

    Without sweeps: ``evaluation.confirm_rollouts`` fresh rollouts from the spec's starts. Each row holds the success
    and hold rates with Wilson 95% intervals and the mean task metrics with bootstrap 95% intervals. ``loaded``: the
    run as `open_run` checked it (the CLI opens it first, to print its notes); else the run's own spec. A run folder
    holding a link (``eval -> ../other``) is refused before any rollout: results are never written through one.
    ``progress``: one line on stderr per round of rollouts (``eval: episode 40/400, 12 s elapsed``)."""
    if out_dir is None:
        refuse_links(Path(run_dir))
    loaded = loaded or open_run(run_dir, checkpoint=checkpoint)
    spec, policy = loaded.spec, loaded.policy
    n = rollouts or spec.evaluation.confirm_rollouts
    task = make_task(spec, n)
    check_sizes(loaded, task.observation_size, task.action_size)
    jitter = start_jitter(spec)
    rows: list[dict] = []
    try:
        plan = [(s.name, s.values) for s in sweeps] or [("none", [float("nan")])]
        total = sum(len(values) for _, values in plan) * len(modes) * n
        lines = EpisodeLines("eval", total, quiet=not progress, hardware=spec.backend == "hardware")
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
                        task,
                        policy,
                        spec,
                        0,
                        MODES[mode],
                        rollouts=n,
                        seed_offset=offset,
                        init_angle=starts,
                        on_episodes=lines.at(len(rows) * n),
                    )
                    rows.append(_row(name, value, mode, result, ro))
    finally:
        task.close()
    _write(Path(out_dir) if out_dir is not None else run_dir / "eval", rows, loaded)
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


def _write(out: Path, rows: list[dict], loaded: LoadedRun) -> None:
    with writing(out):
        real_dir(out)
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
    summary["evaluated_under"] = {
        "spec": loaded.spec_source,
        "spec_sha256": loaded.spec_sha256,
        "trained_spec_sha256": loaded.trained_spec_sha256,
        "same_spec": loaded.same_spec,
    }
    atomic_write_text(out / RUN_SPEC, run_spec_text(loaded.spec))
    atomic_write_text(out / "robustness.json", strict_json(summary, indent=2) + "\n")


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
