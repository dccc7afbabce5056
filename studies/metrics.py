"""The registered metrics of each study (studies/results/PREREGISTRATION.md), from run folders to `Finding`s.

`python -m studies` runs the sweeps and writes the folders; this module only reads runs and rolls policies out.
Trained-policy rollouts use evaluation seeds (`EVAL_SEED_OFFSET` + 1000 x run seed), disjoint from every training,
evaluation and confirmation seed, so they are fresh episodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from dexspec.compile.sim_task import SimVectorTask
from dexspec.runtime.evaluate import EVAL_SEED_OFFSET, open_run
from dexspec.schema.catalog import DCLAW_SERVO
from studies import vibration as vib
from studies.verdicts import Finding, judge, learning_steps

ROLLOUTS = 20  # deterministic rollouts per trained policy for the trajectory metrics
#: The registered gentleness metrics (PREREGISTRATION.md item 5): per-run key -> its label in the verdict table.
GENTLENESS = (
    ("peak_object_speed", "peak valve speed (rad/s)"),
    ("peak_joint_speed", "peak joint speed (rad/s, physics rate)"),
    ("action_change", "mean abs(a_t - a_(t-1)) per step"),
)


@dataclass
class StudyRun:
    """One job of a study sweep: its configuration label (the swept override's value), seed, folder, summary."""

    label: str
    seed: int
    path: Path
    summary: dict

    @property
    def trained(self) -> bool:
        return bool(self.summary.get("trained"))


@dataclass
class Trajectories:
    """Deterministic rollouts of one policy: control-rate joint angles and object angle, physics-rate joint angles,
    the actions; their sample periods."""

    joints: np.ndarray  # (N, T, J) control rate
    joints_fine: np.ndarray  # (N, T * frame_skip, J) physics rate
    object_angle: np.ndarray  # (N, T)
    actions: np.ndarray  # (N, T, A)
    dt: float
    dt_fine: float


def policy_trajectories(
    run: Path, checkpoint: str = "trained", rollouts: int = ROLLOUTS, seed: int = 0
) -> Trajectories:
    """Roll the run's deterministic policy out ``rollouts`` times from the spec's starts."""
    loaded = open_run(run, checkpoint=checkpoint)
    spec, policy = loaded.spec, loaded.policy
    task = SimVectorTask(spec, rollouts)
    try:
        task.set_substep_recording(True)
        q = [i for i, name in enumerate(task.observation_names) if name.startswith("q/")]
        obs = task.reset(seed=EVAL_SEED_OFFSET + 1000 * seed + 999)
        joints, fine, angle, actions = [], [], [], []
        for _ in range(spec.algorithm.horizon):
            joints.append(obs[:, q])
            action = policy.act(torch.from_numpy(obs), None, True).numpy()
            step = task.step(np.clip(action, -1.0, 1.0))
            actions.append(action)
            fine.append(step.info["joint_angles_substeps"][:, :, : len(q)])
            angle.append(step.info["object_angle"])
            obs = step.observation
        dt = spec.control_period
        return Trajectories(
            np.stack(joints, 1),
            np.concatenate(fine, 1),
            np.stack(angle, 1),
            np.stack(actions, 1),
            dt,
            dt / task.frame_skip,
        )
    finally:
        task.close()


def by_label(runs: list[StudyRun]) -> dict[str, list[StudyRun]]:
    out: dict[str, list[StudyRun]] = {}
    for run in runs:
        out.setdefault(run.label, []).append(run)
    return out


def steps_of(runs: list[StudyRun]) -> list[float | None]:
    return [learning_steps(r.summary) for r in runs]


def learning_finding(study: str, claim: str, groups: dict, a: str, b: str, expect: str = "higher") -> Finding:
    """Env steps to confirmed trained (censored at the budget), b against a."""
    reached = {k: sum(r.trained for r in groups[k]) for k in (a, b)}
    return judge(
        study,
        claim,
        "env steps to confirmed trained (budget if never)",
        (a, steps_of(groups[a])),
        (b, steps_of(groups[b])),
        expect,  # pyright: ignore[reportArgumentType]
        note=f"trained {reached[a]}/{len(groups[a])} vs {reached[b]}/{len(groups[b])}",
    )


def trained_policy_metrics(runs: list[StudyRun], checkpoint: str = "trained") -> dict[str, dict[str, float]]:
    """Per run (keyed by folder): jerk, high-band share, peak joint and object speed, action smoothness, each the
    mean over the rollouts of that run's policy; runs without that checkpoint are left out."""
    out: dict[str, dict[str, float]] = {}
    for run in runs:
        if checkpoint == "trained" and not run.trained:
            continue
        tr = policy_trajectories(run.path, checkpoint, seed=run.seed)
        out[str(run.path)] = {
            "jerk": float(vib.jerk_rms(tr.joints, tr.dt).mean()),
            "high_band_share": float(vib.high_band_share(tr.joints_fine, tr.dt_fine).mean()),
            "peak_joint_speed": float(vib.peak_speed(tr.joints_fine, tr.dt_fine).mean()),
            "peak_object_speed": float(vib.peak_speed(tr.object_angle, tr.dt).mean()),
            "action_change": float(vib.action_smoothness(tr.actions).mean()),
            "over_limit_share": float(
                (np.abs(np.diff(tr.joints_fine[:, :, :9], axis=1)) / tr.dt_fine > 1.1 * DCLAW_SERVO.max_velocity).mean()
            ),
            "rms_motion": float(vib.rms_motion(tr.joints).mean()),
        }
    return out


def metric_values(runs: list[StudyRun], per_run: dict[str, dict[str, float]], key: str) -> list[float | None]:
    return [per_run[str(r.path)][key] for r in runs if str(r.path) in per_run]


MATCH_TOLERANCE = 0.02  # a mode whose achieved RMS misses the target by more than this share is named in its note


def random_action_vibration(specs: dict, episodes: int = 16, horizon: int = 40, seed: int = 1) -> dict[str, dict]:
    """Per action mode, under uniform random actions: the amplitude match and, per episode, high-band share and jerk
    of the joint angles at the matched scale, and the paper's absolute Fourier measure at full scale.

    The match: on the same episodes, every mode's full-scale `vib.induced_rms` (the joint motion the random actions
    add to the mode's zero-action trace, control rate); the target is the smallest of them, so that every mode
    reaches it with a scale <= 1; each mode's scale is bisected to it (`vib.matched_scale`) and the induced RMS it
    achieves there is recorded beside it (``achieved_rms``), with the total motion (``rms_motion``, per episode) too;
    ``_target_rms`` names the target and the mode that set it."""
    full = {mode: vib.induced_rms(spec, episodes, horizon, seed) for mode, spec in specs.items()}
    smallest = min(full, key=lambda mode: full[mode])
    target = full[smallest]
    out: dict[str, dict] = {}
    for mode, spec in specs.items():
        scale = 1.0 if mode == smallest else vib.matched_scale(spec, target, episodes, horizon, seed)
        fine = vib.random_action_joint_angles(spec, episodes, horizon, seed=seed, scale=scale)
        coarse = vib.random_action_joint_angles(spec, episodes, horizon, seed=seed, physics_rate=False, scale=scale)
        dt_fine = spec.control_period * horizon / fine.shape[1]
        out[mode] = {
            "scale": scale,
            "full_scale_rms": full[mode],
            "achieved_rms": vib.induced_rms(spec, episodes, horizon, seed, scale),
            "rms_motion": vib.rms_motion(coarse).tolist(),
            "high_band_share": vib.high_band_share(fine, dt_fine).tolist(),
            "jerk": vib.jerk_rms(coarse, spec.control_period).tolist(),
            "paper_fourier": vib.paper_fourier_measure(spec, episodes, horizon, seed).tolist(),
        }
    out["_target_rms"] = {
        "value": target,
        "mode": smallest,
        "rule": "smallest full-scale induced RMS (motion added to the zero-action trace) among the modes",
    }
    return out


def amplitude_note(random: dict, mode: str) -> str:
    """``mode``'s amplitude match as its verdict note prints it: scale, achieved induced RMS, the target; a miss
    beyond `MATCH_TOLERANCE` is said."""
    row, target = random[mode], random["_target_rms"]["value"]
    note = f"{mode}: action scale {row['scale']:.3f}, achieved RMS {row['achieved_rms']:.3f} rad (target {target:.3f})"
    miss = abs(row["achieved_rms"] - target) / target if target > 0 else 0.0
    if miss > MATCH_TOLERANCE:
        note += f", MISSES the target by {100 * miss:.1f}%"
    return note
