"""`dexspec run`: train a spec through Hydra (one run, a `-m` sweep, or resuming a run folder)."""

from __future__ import annotations

from pathlib import Path

import typer


def _fail(errors: list[str]) -> None:
    for line in errors:
        typer.echo(line, err=True)
    raise typer.Exit(1)


def run(
    spec: str = typer.Argument(None, help="spec file (a Hydra primary config); omit with --resume"),
    overrides: list[str] = typer.Argument(
        None, help="Hydra overrides: reward=r1 algorithm.step_size=0.05 +randomization.friction=[0.8,1.2] ..."
    ),
    multirun: bool = typer.Option(False, "-m", "--multirun", help="sweep: reward=r1,r2,r3 seed=0,1,2"),
    resume: Path = typer.Option(None, "--resume", help="continue the run in this folder (its spec.yaml)"),
    quiet: bool = typer.Option(False, "--quiet", help="no per-iteration console output"),
) -> None:
    """Train SPEC with Hydra overrides; run folders go to outputs/ (sweeps to outputs/multirun/) in Hydra's layout.

    Every job of a sweep is validated before any simulation starts; errors name the file line or the override.
    """
    from dexspec.schema.loader import SpecError

    overrides = list(overrides or [])
    if resume is not None:
        if spec is not None or overrides or multirun:
            _fail(["--resume takes only the run folder: its spec.yaml is the spec (no SPEC, overrides or -m)"])
        _resume(resume, quiet)
        return
    if spec is None:
        _fail(["missing SPEC: dexspec run SPEC [KEY=VALUE...] [-m]  (or dexspec run --resume RUN_DIR)"])

    from dexspec.launch.hydra_app import launch

    try:
        run_dirs = launch(Path(spec), overrides, multirun=multirun, quiet=quiet)
    except SpecError as exc:
        _fail(exc.errors)
    except Exception as exc:
        _fail_on_run_folder(exc, getattr(exc, "run_dir", None), [spec, *overrides])
        raise
    for run_dir in run_dirs:
        typer.echo(f"run folder: {run_dir}")


def _resume(run_dir: Path, quiet: bool) -> None:
    """Reload RUN_DIR/spec.yaml (validated as a Spec) and continue training in that same folder."""
    from dexspec.launch.hydra_app import validate_jobs
    from dexspec.launch.tasks import make_task
    from dexspec.runtime import trainer
    from dexspec.schema.loader import SpecError

    spec_file = run_dir / "spec.yaml"
    if not spec_file.is_file():
        _fail([f"{spec_file}: no such file; --resume expects a run folder written by dexspec run"])
    try:
        (spec,) = validate_jobs(spec_file, [[]])
    except SpecError as exc:
        _fail(exc.errors)
    try:
        trainer.train(spec, run_dir.resolve(), make_task, resume=True, quiet=quiet)
    except Exception as exc:
        _fail_on_run_folder(exc, run_dir, None)
        raise
    typer.echo(f"run folder: {run_dir}")


def _fail_on_run_folder(exc: Exception, run_dir: Path | None, command: list[str] | None) -> None:
    """A run folder the runtime refuses (already holds a run, nothing to resume), or a stopped run: its message and
    what to do next, not a traceback. ``command``: the SPEC and overrides of a new run (None for --resume)."""
    from dexspec.core.task import TaskError
    from dexspec.runtime.run_folder import RunFolderError

    if isinstance(exc, RunFolderError):
        _fail([str(exc)])
    if isinstance(exc, TaskError):
        _fail([f"stopped: {exc}", _next_step(run_dir, command)])


def _next_step(run_dir: Path | None, command: list[str] | None) -> str:
    """Resume only a folder that holds a checkpoint; otherwise nothing is lost and the way on is a new run."""
    import shlex

    from dexspec.runtime.run_folder import RunFolder

    if run_dir is None:
        return "fix the cause, then start the run again"
    if RunFolder(Path(run_dir), []).has_checkpoint():
        return (
            f"every finished iteration is kept in {run_dir}; fix the cause, then resume with: "
            f"dexspec run --resume {shlex.quote(str(run_dir))}"
        )
    again = f": dexspec run {shlex.join(command)}" if command else ""
    return f"no iteration finished ({run_dir} holds no checkpoint to resume); fix the cause, then start again{again}"


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("run", context_settings={"allow_interspersed_args": True})(run)
