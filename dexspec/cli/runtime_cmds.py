"""`dexspec demos generate|show|record` and `dexspec eval`: the runtime's commands besides `run`."""

from __future__ import annotations

from pathlib import Path

import typer

from dexspec.schema.json_text import dumps as strict_json

demos_app = typer.Typer(
    help="Demonstrations for DAPG: generate from scripted controllers, record, inspect.", no_args_is_help=True
)


def _fail(message: str, code: int = 1) -> None:
    from dexspec.cli.common import fail

    fail(message, code)


def _check_demo_args(n: int, out: Path) -> None:
    """Usage errors of `demos generate|record`, found before a spec is loaded or a simulator built (exit 2)."""
    if n < 1:
        _fail(f"error: --n: expected a number of demos >= 1, got {n}", 2)
    if out.is_dir():
        _fail(f"error: --out {out}: is a folder; expected the .mcap file to write (e.g. {out / 'demos.mcap'})", 2)


def _check_demonstrator(controller: str | None, policy: Path | None, checkpoint: str | None) -> str:
    """Usage errors of --controller/--policy/--checkpoint (exit 2); the checkpoint to load with --policy."""
    if controller is not None and policy is not None:
        _fail("error: --controller and --policy: pick one demonstrator (a scripted controller or a run's policy)", 2)
    if checkpoint is not None and policy is None:
        _fail("error: --checkpoint: only with --policy RUN_FOLDER", 2)
    if controller is not None:
        from dexspec.demos.scripted import CONTROLLERS

        if controller not in CONTROLLERS:
            _fail(f"error: --controller {controller}: expected one of {', '.join(CONTROLLERS)}", 2)
    if policy is None:
        return ""
    # the run's confirmed policy where it has one, else its final one
    checkpoint = checkpoint or ("trained" if (policy / "checkpoints" / "trained.pt").is_file() else "latest")
    _check_run_files(policy, checkpoint)
    return checkpoint


def _load(spec_path: Path, overrides: list[str], require_demos: bool = True):
    from dexspec.cli.common import load_spec_or_exit

    return load_spec_or_exit(spec_path, overrides, require_demos=require_demos)


@demos_app.command("generate")
def generate(
    spec: Path = typer.Argument(..., help="spec file, e.g. specs/valve_dapg.yaml"),
    overrides: list[str] = typer.Argument(None, help="KEY=VALUE overrides"),
    n: int = typer.Option(20, "--n", help="number of successful demos to keep"),
    out: Path = typer.Option(..., "--out", help="output .mcap file"),
    seed: int = typer.Option(0, help="seed of the initial states"),
    horizon: int = typer.Option(0, "--horizon", help="control steps per demo (0: the spec's algorithm.horizon)"),
    execution_noise: float = typer.Option(
        0.1, "--execution-noise", help="std of the Gaussian noise on executed actions (labels stay clean)"
    ),
    controller: str = typer.Option(
        None, "--controller", help="scripted controller by name (valve, box, door; default: the object's type)"
    ),
    policy: Path = typer.Option(None, "--policy", help="a run folder: its deterministic policy is the demonstrator"),
    checkpoint: str = typer.Option(
        None, "--checkpoint", help="with --policy: latest | trained | hold (default: trained if the run has it)"
    ),
) -> None:
    """Roll the task's scripted controller (slow, suboptimal, successful), or a trained run's policy, and save N demos.

    Example: dexspec demos generate specs/valve_dapg_wide.yaml --n 20 --horizon 60 --out specs/demos/valve_wide_20.mcap

    Example: dexspec demos generate specs/valve_dapg.yaml --policy outputs/2026-12-14/18-00-00 --n 20 --out d.mcap
    """
    from dexspec.demos.format import DemoFileError, write_demos
    from dexspec.demos.generate import generate_demos

    _check_demo_args(n, out)
    demonstrator = _check_demonstrator(controller, policy, checkpoint)
    if horizon < 0:
        _fail(f"error: --horizon: expected a number of control steps >= 1 (0: the spec's), got {horizon}", 2)
    if not 0.0 <= execution_noise <= 1.0:
        _fail(f"error: --execution-noise: expected a std in [0, 1], got {execution_noise}", 2)
    loaded = _load(spec, overrides or [], require_demos=False)  # the demos are what we are about to make
    if policy is not None:
        from dexspec.cli.demo_policy import policy_demonstrator
        from dexspec.runtime.run_folder import RunFolderError

        try:
            actor = policy_demonstrator(policy, demonstrator, loaded, str(spec))
        except RunFolderError as error:
            _fail(str(error))
        made_by = actor.description
    else:
        from dexspec.demos.scripted import make_scripted_controller

        try:
            actor = make_scripted_controller(loaded, controller)
        except ValueError as error:
            _fail(f"error: {error}")
        made_by = f"scripted controller {controller or loaded.object.type}"
    try:
        episodes = generate_demos(
            loaded,
            n,
            seed=seed,
            horizon=horizon or None,
            execution_noise=execution_noise,
            controller=actor,
            demonstrator=made_by if policy is not None else None,
        )
    except DemoFileError as error:
        _fail(str(error))
    length = horizon or loaded.algorithm.horizon
    source = f"{made_by}, seed {seed}, {length} steps a demo, execution noise {execution_noise:g}"
    try:
        write_demos(out, loaded, episodes, source=source)
    except OSError as error:  # a read-only folder, a full disk, a link at --out (refused, never written through)
        _fail(f"error: --out {out}: cannot write it ({error.strerror or type(error).__name__})")
    typer.echo(f"wrote {len(episodes)} demos ({sum(len(e.actions) for e in episodes)} steps) to {out}")


@demos_app.command("show")
def show(
    file: Path = typer.Argument(..., help="demo .mcap file"),
    as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
) -> None:
    """Summarize a demo file: header, episode count, lengths, returns, success.

    Example: dexspec demos show specs/demos/valve_20.mcap
    """
    import numpy as np

    from dexspec.demos.format import DemoFileError, read_demos

    try:
        meta, episodes = read_demos(file)
    except DemoFileError as error:
        _fail(str(error))
    returns = [float(e.rewards.sum()) for e in episodes if e.rewards is not None]
    info = {
        **meta,
        "episodes": len(episodes),
        "steps": int(sum(len(e.actions) for e in episodes)),
        "mean_return": float(np.mean(returns)) if returns else None,
        "success": int(sum(e.success for e in episodes)),
    }
    if as_json:
        typer.echo(strict_json(info, indent=2))
        return
    for key, value in info.items():
        typer.echo(f"{key:>18}: {value}")


@demos_app.command("record")
def record(
    spec: Path = typer.Argument(..., help="spec file with backend: hardware"),
    overrides: list[str] = typer.Argument(None, help="KEY=VALUE overrides"),
    n: int = typer.Option(20, "--n", help="number of demos"),
    out: Path = typer.Option(..., "--out", help="output .mcap file"),
) -> None:
    """Kinesthetic teaching on the robot: finger torque off, a person moves the fingers; Enter starts/stops a demo.

    Example: dexspec demos record specs/valve_hw.yaml --n 20 --out demos/valve_kinesthetic.mcap
    """
    from dexspec.hardware.driver.record import record_demos_interactive

    _check_demo_args(n, out)
    loaded = _load(spec, overrides or [], require_demos=False)
    from dexspec.core.task import TaskError

    try:
        count = record_demos_interactive(loaded, n, out)
    except TaskError as exc:  # a safety stop, a port that cannot be used: one line, the robot is torque-off
        _fail(f"recording stopped: {exc} (demos recorded so far are in {out})")
    typer.echo(f"wrote {count} demos to {out}")


def eval_command(
    run_dir: Path = typer.Argument(..., help="run folder (outputs/...)"),
    rollouts: int = typer.Option(
        None, "--rollouts", help="rollouts per condition and mode (default: the spec's evaluation.confirm_rollouts)"
    ),
    sweep: list[str] = typer.Option(None, "--sweep", help="init_angle=-45deg:45deg:7 or noise=0:0.2:5 (repeatable)"),
    mode: str = typer.Option("both", "--mode", help="deterministic | stochastic | both (policy mean or samples)"),
    seed: int = typer.Option(0, help="evaluation seed (seeds are disjoint from every training seed)"),
    checkpoint: str = typer.Option(
        "latest", "--checkpoint", help="latest | trained | hold: the final policy or the one confirmed there"
    ),
    spec_file: Path = typer.Option(
        None, "--spec", help="evaluate under this resolved spec instead of the one the policy was trained with"
    ),
    quiet: bool = typer.Option(False, "--quiet", help="no progress lines (one per round of rollouts) on stderr"),
) -> None:
    """Evaluate a trained run with the confirmation protocol: success and hold rates with Wilson 95% intervals, task
    metrics with bootstrap 95% intervals; with --sweep, the paper's robustness study (each rollout its own start).

    The run's spec.yaml must be the spec its checkpoint was trained with (spec_sha256); to evaluate under another
    (or an edited) spec on purpose, pass it with --spec: the output and eval/robustness.json then say so.

    Example: dexspec eval outputs/2026-12-14/18-00-00 --sweep init_angle=-45deg:45deg:7 --sweep noise=0:0.2:5
    """
    modes = ("deterministic", "stochastic") if mode == "both" else (mode,)
    if any(m not in ("deterministic", "stochastic") for m in modes):
        _fail(f"--mode '{mode}': expected deterministic, stochastic or both", 2)
    _check_run_files(run_dir, checkpoint)  # before torch and MuJoCo are imported: a wrong name answers at once
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.evaluate import evaluate_run, open_run, parse_sweep
    from dexspec.runtime.run_folder import RunFolderError

    try:
        sweeps = [parse_sweep(s) for s in sweep or []]
        loaded = open_run(run_dir, spec_file, checkpoint=checkpoint)
        for note in loaded.notes:
            typer.echo(note, err=True)
        rows = evaluate_run(
            run_dir, make_task, rollouts, sweeps, seed, modes, checkpoint, loaded=loaded, progress=not quiet
        )
    except (ValueError, RunFolderError) as error:
        _fail(str(error), 2 if isinstance(error, ValueError) else 1)
    typer.echo(
        f"{'sweep':>10} {'value':>9} {'policy':>13} {'n':>4} {'success [95% CI]':>20} {'hold [95% CI]':>20} "
        f"{'final err/open':>15} {'return':>9}"
    )
    for r in rows:
        final = r.get("final_error", r.get("final_opening"))
        final_text = "" if final is None else f"{final:.3f}"
        typer.echo(
            f"{r['sweep']:>10} {_value(r['value']):>9} {r['mode']:>13} {r['rollouts']:>4} "
            f"{_rate(r, 'success_rate', 'success'):>20} {_rate(r, 'hold_rate', 'hold'):>20} {final_text:>15} "
            f"{r['return_mean']:>9.3f}"
        )
    for note in loaded.notes:  # again below the table, where the numbers are read
        typer.echo(note)
    typer.echo(f"wrote {run_dir / 'eval' / 'robustness.csv'}")


EVAL_CHECKPOINTS = {"latest": "latest.pt", "trained": "trained.pt", "hold": "hold.pt"}


def _check_run_files(run_dir: Path, checkpoint: str) -> None:
    """The run folder, its spec.yaml and the asked-for checkpoint exist (exit 1 with one line if not). Only file
    checks, so the answer comes before the seconds torch and the simulator take to import; their contents are
    checked later, as untrusted input, by the runtime."""
    if checkpoint not in EVAL_CHECKPOINTS:
        _fail(f"--checkpoint {checkpoint}: expected one of {', '.join(EVAL_CHECKPOINTS)}", 2)
    if not (run_dir / "spec.yaml").is_file():
        _fail(f"{run_dir}: not a run folder (no spec.yaml)")
    path = run_dir / "checkpoints" / EVAL_CHECKPOINTS[checkpoint]
    if not path.is_file():
        never = "saved a checkpoint" if checkpoint == "latest" else f"reached '{checkpoint}'"
        _fail(f"{path}: no such checkpoint (the run never {never}?)")


def _value(value: float) -> str:
    """A sweep value; the no-sweep row has none (NaN inside, null in robustness.json, "-" here)."""
    return "-" if value != value else f"{value:.4g}"


def _rate(row: dict, key: str, prefix: str) -> str:
    return f"{row[key]:.2f} [{row[f'{prefix}_low']:.2f}-{row[f'{prefix}_high']:.2f}]"


def register(app: typer.Typer) -> None:
    app.add_typer(demos_app, name="demos")
    app.command("eval")(eval_command)
