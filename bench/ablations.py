"""The paper's design-choice studies, each one `dexspec run -m` sweep, with the plots committed to docs/results/.

    python bench/ablations.py --study reward      # reward r1 / r2 / r3: learning progress
    python bench/ablations.py --study action      # action modes: learning progress + vibration metric
    python bench/ablations.py --study sim2real    # A / B / C: success on a held-out "real" simulator variant
    python bench/ablations.py --study all --iterations 30 --trajectories 60

Each study runs the documented command line (`dexspec run specs/valve_npg.yaml -m ... hydra/launcher=joblib`) in
--workdir, then `dexspec report` on the sweep into docs/results/<study>/. The budget flags shorten training (this
machine has 2 shared cores); the numbers in docs/results/*/README.md say which budget produced them.

The held-out "real" variant for sim2real is the same simulator with the PD position gain scaled by 0.6, the damping
gain by 1.4 and contact friction by 1.3 (fixed multipliers, not ranges): a plant none of the policies trained on,
but inside the randomization ranges of B and C ([0.5, 1.5]), as a real robot would be after a careful choice.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SPEC = REPO / "specs" / "valve_npg.yaml"
STUDIES = {
    "reward": ["reward=r1,r2,r3"],
    "action": ["action=position,velocity,acceleration,torque,torque_rate"],
    "sim2real": ["sim2real=A,B,C"],
}
REAL_VARIANT = {"kp": 0.6, "kd": 1.4, "friction": 1.3}


def run_sweep(study: str, args: argparse.Namespace, workdir: Path) -> Path:
    """The documented one-liner for this study, with the budget overrides; returns the sweep folder."""
    command = [
        sys.executable,
        "-c",
        "from dexspec.cli import main; main()",
        "run",
        str(SPEC),
        "-m",
        *STUDIES[study],
        f"seed={','.join(str(s) for s in args.seeds)}",
        "hydra/launcher=joblib",
        f"hydra.launcher.n_jobs={args.jobs}",
        f"algorithm.iterations={args.iterations}",
        f"algorithm.trajectories_per_iter={args.trajectories}",
        f"evaluation.rollouts={args.rollouts}",
        *args.extra,
        "--quiet",
    ]
    print("$ dexspec", " ".join(command[3:]), flush=True)
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    start = time.perf_counter()
    result = subprocess.run(command, cwd=workdir, env=env, capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(result.stdout[-4000:] + result.stderr[-4000:])
        raise SystemExit(f"{study}: dexspec run failed ({result.returncode})")
    folders = [Path(m) for m in re.findall(r"^run folder: (.+)$", result.stdout, flags=re.M)]
    print(f"{study}: {len(folders)} runs in {time.perf_counter() - start:.0f} s", flush=True)
    return folders[0].parent


def vibration_study(out: Path, episodes: int, horizon: int) -> list[dict]:
    """Vibration metric per action mode (random actions, no training); CSV + bar plot."""
    from dexspec.analysis.vibration import high_frequency_magnitude, random_action_joint_angles, smoothness
    from dexspec.launch.hydra_app import validate_jobs

    rows = []
    for mode in STUDIES["action"][0].split("=", 1)[1].split(","):
        (spec,) = validate_jobs(SPEC, [[f"action={mode}"]])
        vib = high_frequency_magnitude(random_action_joint_angles(spec, episodes=episodes, horizon=horizon))
        coarse = high_frequency_magnitude(random_action_joint_angles(spec, episodes, horizon, physics_rate=False))
        rows.append(
            {
                "action_mode": mode,
                "vibration_rad": vib,
                "smoothness": smoothness(vib),
                "vibration_rad_control_rate": coarse,
                "smoothness_control_rate": smoothness(coarse),
                "episodes": episodes,
                "horizon": horizon,
            }
        )
    _write_csv(out / "vibration.csv", rows)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.bar([r["action_mode"] for r in rows], [r["smoothness"] for r in rows], color="tab:blue")
    ax.set_ylabel("smoothness = -log10(high-freq. |FFT| sum, rad)\nhigher = fewer vibrations")
    ax.set_xlabel("action mode (random actions at the control rate, physics-rate joint trace; no training)")
    ax.set_title("Vibration metric of joint-angle trajectories")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "vibration.png", dpi=120)
    plt.close(fig)
    return rows


def sim2real_eval(sweeps: list[Path], out: Path, rollouts: int) -> list[dict]:
    """Each trained policy evaluated on its nominal simulator and on the held-out variant (deterministic and
    stochastic policy); bars are the mean over seeds, whiskers the min-max."""
    import torch

    from dexspec.analysis.runs import find_runs, group_runs
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.evaluate import load_run
    from dexspec.runtime.sampler import collect
    from dexspec.schema.models import Range

    rows = []
    for label, runs in group_runs([r for sweep in sweeps for r in find_runs(sweep)]).items():
        for run in runs:
            spec, policy = load_run(run.path)
            nominal = spec.model_copy(deep=True)
            nominal.randomization.kp = nominal.randomization.kd = nominal.randomization.friction = None
            real = spec.model_copy(deep=True)
            for key, value in REAL_VARIANT.items():
                setattr(real.randomization, key, Range(low=value, high=value))
            for variant, variant_spec in (("sim (nominal)", nominal), ("held-out real variant", real)):
                task = make_task(variant_spec, rollouts)
                try:  # the deterministic policy (the paper's protocol) and the stochastic one, each its own seeds
                    det, sto = (
                        collect(
                            task,
                            policy,
                            rollouts,
                            spec.algorithm.horizon,
                            seed=base + run.seed,
                            deterministic=deterministic,
                            generator=torch.Generator().manual_seed(k),
                        )
                        for k, (base, deterministic) in enumerate(((10_007, True), (20_011, False)))
                    )
                finally:
                    task.close()
                rows.append(
                    {
                        "strategy": label,
                        "seed": run.seed,
                        "variant": variant,
                        "rollouts": rollouts,
                        "success_rate": float(det.success.mean()),
                        "return_mean": float(det.returns.mean()),
                        "stochastic_success_rate": float(sto.success.mean()),
                        "stochastic_return_mean": float(sto.returns.mean()),
                        "run": str(run.path),
                    }
                )
    _write_csv(out / "sim2real_success.csv", rows)
    plt = _plt()
    labels = list(dict.fromkeys(r["strategy"] for r in rows))
    variants = ("sim (nominal)", "held-out real variant")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    width = 0.38
    panels = (
        (axes[0], "success_rate", 100.0, "success (%), deterministic policy"),
        (axes[1], "stochastic_success_rate", 100.0, "success (%), stochastic policy"),
        (axes[2], "stochastic_return_mean", 1.0, "mean episode return, stochastic policy"),
    )
    summary = []
    for ax, key, scale, ylabel in panels:
        for k, variant in enumerate(variants):
            chosen = [[scale * r[key] for r in rows if r["strategy"] == s and r["variant"] == variant] for s in labels]
            means = [sum(v) / max(1, len(v)) for v in chosen]
            spread = [
                [m - min(v) for m, v in zip(means, chosen, strict=True)],
                [max(v) - m for m, v in zip(means, chosen, strict=True)],
            ]
            bars = ax.bar(
                [i + (k - 0.5) * width for i in range(len(labels))],
                means,
                width,
                label=variant,
                yerr=spread if max(len(v) for v in chosen) > 1 else None,
                capsize=3,
            )
            ax.bar_label(bars, fmt="%.0f", fontsize=7, padding=2)
            summary += [
                {
                    "metric": key,
                    "strategy": s,
                    "variant": variant,
                    "mean": m,
                    "min": min(v),
                    "max": max(v),
                    "seeds": len(v),
                }
                for s, m, v in zip(labels, means, chosen, strict=True)
            ]
        ax.set_xticks(range(len(labels)), labels)
        ax.set_ylabel(ylabel)
        ax.set_xlabel("A: no randomization, B: PID + friction, C: B + prev. action", fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylim(0, 105)
    axes[1].set_ylim(0, 105)
    seeds = len({r["seed"] for r in rows})
    fig.suptitle(
        f"Transfer to a held-out simulator variant (kp x{REAL_VARIANT['kp']}, kd x{REAL_VARIANT['kd']}, "
        f"friction x{REAL_VARIANT['friction']}); mean over {seeds} seed(s), whiskers min-max",
        fontsize=10,
    )
    _write_csv(out / "sim2real_summary.csv", summary)
    fig.tight_layout()
    fig.savefig(out / "sim2real_success.png", dpi=120)
    plt.close(fig)
    return rows


def _run_records(sweep: Path) -> list[dict]:
    """What each run actually did (budget and outcome), read back from its run folder."""
    from dexspec.analysis.runs import find_runs

    keys = (
        "iterations",
        "env_steps",
        "wall_s",
        "robot_hours",
        "final_return",
        "final_eval_success",
        "trained",
        "random_return",
    )
    return [
        {
            "run": str(r.path),
            "overrides": r.overrides,
            "trajectories_per_iter": r.spec["algorithm"]["trajectories_per_iter"],
            **{k: r.summary.get(k) for k in keys},
        }
        for r in find_runs(sweep)
    ]


def _git_version() -> str:
    """The commit the runs' code came from (physics and runtime change while the team works), '+dirty' if edited."""
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True).stdout
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--", "dexspec"], cwd=REPO, capture_output=True, text=True
    ).stdout
    return head.strip() + ("+dirty" if dirty.strip() else "")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--study", choices=[*STUDIES, "all", "vibration"], default="all")
    parser.add_argument("--iterations", type=int, default=30)
    parser.add_argument("--trajectories", type=int, default=60, help="trajectories per NPG iteration")
    parser.add_argument("--rollouts", type=int, default=10, help="evaluation rollouts per iteration")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--jobs", type=int, default=3, help="joblib processes")
    parser.add_argument("--workdir", type=Path, default=Path("/tmp/dexspec-ablations"))
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "results")
    parser.add_argument("--extra", nargs="*", default=[], help="more overrides: evaluation.stop_when_trained=false")
    parser.add_argument(
        "--reuse",
        type=Path,
        nargs="+",
        default=None,
        help="existing sweep folder(s), e.g. more seeds of the same study: report/evaluate only",
    )
    parser.add_argument("--eval-rollouts", type=int, default=30, help="sim2real evaluation rollouts per policy")
    args = parser.parse_args()
    from dexspec.analysis.report import build_report

    args.workdir.mkdir(parents=True, exist_ok=True)
    studies = list(STUDIES) if args.study == "all" else [args.study]
    for study in studies:
        out = args.out / ("action" if study == "vibration" else study)
        out.mkdir(parents=True, exist_ok=True)
        code_key = "report_code" if args.reuse else "code"  # --reuse: the runs were trained by earlier code
        record: dict = {
            "study": study,
            code_key: _git_version(),
            "budget": json.loads(json.dumps({k: v for k, v in vars(args).items() if k != "study"}, default=str)),
        }
        if study == "vibration":
            record["vibration"] = vibration_study(out, episodes=16, horizon=200)
        else:
            start = time.perf_counter()
            sweeps = args.reuse or [run_sweep(study, args, args.workdir)]
            if args.reuse is None:
                record["train_wall_s"] = round(time.perf_counter() - start, 1)
            record["sweeps"] = [str(s) for s in sweeps]
            record["runs"] = [r for s in sweeps for r in _run_records(s)]
            build_report(sweeps, out)
            if study == "action":
                record["vibration"] = vibration_study(out, episodes=16, horizon=200)
            if study == "sim2real":
                record["sim2real"] = sim2real_eval(sweeps, out, rollouts=args.eval_rollouts)
        name = "vibration.json" if study == "vibration" else "run.json"  # do not clobber the action study's record
        (out / name).write_text(json.dumps(record, indent=2) + "\n")
        print(f"{study}: wrote {out}", flush=True)


if __name__ == "__main__":
    main()
