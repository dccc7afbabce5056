"""`dexspec run`: train a spec through Hydra (one run, a `-m` sweep, or resuming a run folder).

Exit codes: 0 finished, 1 invalid spec or a run folder the runtime refuses (one line each), 130 interrupted by
Ctrl-C (every finished iteration saved; ``--resume`` continues), so scripts and launchers know a run did not finish.
On hardware, SIGTERM, SIGHUP and SIGQUIT exit 128 + signum (143, 129, 131) once every servo is torque-off
(`dexspec.hardware.driver.signals`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from dexspec.cli.common import fail

INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for a process ended by Ctrl-C

RUN_HELP = """Train SPEC with Hydra overrides; run folders go to outputs/ (sweeps to outputs/multirun/) in Hydra's
layout.

Every job of a sweep is validated before any simulation starts; errors name the file line or the override.

\b
Examples:
  dexspec run specs/valve_npg.yaml
  dexspec run valve_npg algorithm.iterations=20 seed=3 --quiet       # a shipped spec by name
  dexspec run specs/valve_npg.yaml randomization.friction=[0.8,1.2]  # any schema field, in the YAML or not
  dexspec run specs/valve_npg.yaml -m reward=r1,r2,r3 seed=0,1,2     # a 9-job sweep
  dexspec run specs/valve_npg.yaml -m algorithm.step_size=range(0.05,0.2,0.05) hydra/launcher=joblib
  dexspec run --resume outputs/2026-12-14/18-00-00                   # a run folder, or a sweep folder
"""


def run(
    spec: str = typer.Argument(
        None,
        help="spec file (a Hydra primary config) or a shipped spec's name (dexspec specs list); omit with --resume",
    ),
    overrides: list[str] = typer.Argument(
        None, help="Hydra overrides: reward=r1 algorithm.step_size=0.05 randomization.friction=[0.8,1.2] ..."
    ),
    multirun: bool = typer.Option(False, "-m", "--multirun", help="sweep: reward=r1,r2,r3 seed=0,1,2"),
    resume: Path = typer.Option(
        None,
        "--resume",
        help="continue the run in this folder (its spec.yaml), or finish the sweep in this sweep folder",
    ),
    quiet: bool = typer.Option(False, "--quiet", help="no per-iteration console output"),
    allow_code_change: bool = typer.Option(
        False,
        "--allow-code-change",
        help="with --resume: go on under other code than the run or sweep started with (summary.json records both)",
    ),
) -> None:
    from dexspec.schema.loader import SpecError

    overrides = list(overrides or [])
    if resume is not None:
        from dexspec.launch.sweep import is_sweep_folder

        given = ([spec] if spec is not None else []) + overrides
        if is_sweep_folder(resume):
            _resume_sweep(resume, given, quiet, allow_code_change)
            return
        if given or multirun:
            fail(["--resume takes only the run folder: its spec.yaml is the spec (no SPEC, overrides or -m)"], 2)
        _resume(resume, quiet, allow_code_change)
        return
    if allow_code_change:
        fail(["--allow-code-change goes with --resume (a new run records the code it runs on)"], 2)
    if spec is None:
        fail(["missing SPEC: dexspec run SPEC [KEY=VALUE...] [-m]  (or dexspec run --resume RUN_DIR)"], 2)

    from dexspec.cli.common import resolve_spec_arg
    from dexspec.launch.hydra_app import launch

    try:
        run_dirs = launch(Path(resolve_spec_arg(spec)), overrides, multirun=multirun, quiet=quiet)
    except SpecError as exc:
        fail(exc.errors, 2 if exc.usage else 1)
    except KeyboardInterrupt as exc:
        _interrupted(exc, getattr(exc, "run_dir", None))
    except Exception as exc:
        _fail_on_run_folder(exc, getattr(exc, "run_dir", None), [spec, *overrides])
        raise
    for run_dir in run_dirs:
        typer.echo(f"run folder: {run_dir}")


def _resume(run_dir: Path, quiet: bool, allow_code_change: bool = False) -> None:
    """Reload RUN_DIR/spec.yaml (validated as a Spec) and continue training in that same folder."""
    from dexspec.launch.hydra_app import validate_jobs
    from dexspec.launch.tasks import make_task, video_options
    from dexspec.runtime import trainer
    from dexspec.schema.loader import SpecError

    spec_file = run_dir / "spec.yaml"
    if not spec_file.is_file():
        fail([f"{spec_file}: no such file; --resume expects a run folder written by dexspec run"], 2)
    try:
        (spec,) = validate_jobs(spec_file, [[]])
    except SpecError as exc:
        fail(exc.errors, 2 if exc.usage else 1)
    try:
        more: dict[str, Any] = {"allow_code_change": True} if allow_code_change else {}
        more |= video_options(spec)
        trainer.train(spec, run_dir.resolve(), make_task, resume=True, quiet=quiet, **more)
    except KeyboardInterrupt as exc:
        _interrupted(exc, run_dir)
    except Exception as exc:
        _fail_on_run_folder(exc, run_dir, None)
        raise
    typer.echo(f"run folder: {run_dir}")


def _resume_sweep(sweep_dir: Path, overrides: list[str], quiet: bool, allow_code_change: bool = False) -> None:
    """Finish a sweep: skip its finished jobs, resume interrupted ones, run failed or never-started ones."""
    from dexspec.launch.sweep import resume_sweep
    from dexspec.launch.tasks import make_task
    from dexspec.runtime import trainer
    from dexspec.schema.loader import SpecError

    try:
        done = resume_sweep(
            sweep_dir, overrides, trainer.train, make_task, quiet=quiet, allow_code_change=allow_code_change
        )
    except SpecError as exc:
        fail(exc.errors, 2 if exc.usage else 1)
    except KeyboardInterrupt as exc:
        _interrupted(exc, sweep_dir)
    except Exception as exc:
        _fail_on_run_folder(exc, getattr(exc, "run_dir", None), None)
        raise
    for number, what in done:
        typer.echo(f"job {number}: {what} ({sweep_dir / str(number)})")


def _interrupted(exc: KeyboardInterrupt, run_dir: Path | None = None) -> None:
    """Ctrl-C: the trainer's own line after a saved iteration, else (a second Ctrl-C) where to resume; exit 130."""
    from dexspec.runtime.run_folder import RunInterrupted
    from dexspec.runtime.run_start import next_step

    if isinstance(exc, RunInterrupted):
        fail([str(exc)], INTERRUPTED)
    if run_dir is None or not (Path(run_dir) / "spec.yaml").is_file():
        fail(["interrupted before the run started; nothing was trained"], INTERRUPTED)
    fail([f"interrupted; {next_step(Path(run_dir))}"], INTERRUPTED)


def _fail_on_run_folder(exc: Exception, run_dir: Path | None, command: list[str] | None) -> None:
    """A run folder the runtime refuses (already holds a run, nothing to resume), or a stopped run: its message and
    what to do next, not a traceback. ``command``: the SPEC and overrides of a new run (None for --resume)."""
    from dexspec.core.task import TaskError
    from dexspec.runtime.run_folder import RunFolderError

    if isinstance(exc, RunFolderError):
        fail([str(exc)], 1)
    if isinstance(exc, OSError):  # a user path the runtime did not wrap (Hydra's .hydra/ files, the outputs/ folder)
        fail([f"{exc.filename or 'run folder'}: {exc.strerror or exc}"], 1)
    if isinstance(exc, TaskError):
        fail([f"stopped: {exc}", _next_step(run_dir, command)], 1)


def _next_step(run_dir: Path | None, command: list[str] | None) -> str:
    """The command that goes on, and always works: ``dexspec run --resume`` of the folder (or its sweep), which
    resumes from the checkpoint or, before the first one, starts the run over from the folder's spec.yaml. A new
    run's own command only when no run folder was written."""
    import shlex

    from dexspec.runtime.run_start import go_on

    if run_dir is None or not (Path(run_dir) / "spec.yaml").is_file():
        again = f": dexspec run {shlex.join(command)}" if command else ""
        return f"nothing was written; fix the cause, then start again{again}"
    return f"fix the cause, then {go_on(Path(run_dir))}"


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("run", help=RUN_HELP, context_settings={"allow_interspersed_args": True})(run)
