"""`dexspec run` through Hydra: a spec file is a Hydra primary config, each run a Hydra job.

Why Hydra's own machinery (``Hydra.create_main_hydra2`` + ``run``/``multirun``) rather than our own loop: users get
the override grammar, config groups, ``-m`` sweeps, launcher plugins (joblib locally, submitit locally or on SLURM) and
Hydra's run-folder layout with ``.hydra/`` exactly as every other Hydra app, so a sweep that outgrows this machine
runs unchanged on a cluster.

Every job of a sweep is composed and validated once (`dexspec.launch.jobs.load_jobs`) before Hydra launches
anything, so a typo in the third value of a sweep fails in a second, not after two trainings; the job trains that
very spec (`TrainTask`). Hydra composes again for its own bookkeeping: its config once up front (`compose_hydra`,
so a Hydra setting it refuses is one line before any folder exists), once for the sweep, and per job twice (its
basic sweeper's check of the batch and the launcher's job config, for the run folder and ``.hydra/``); none of
those is validated again or trained from.

Run folders: Hydra's ``outputs/DATE/TIME`` has a one-second resolution, and Hydra writes into an existing folder, so
two runs started in the same second would share (and corrupt) one. `launch` therefore creates the folder itself,
atomically (``mkdir`` fails if it exists), adding ``-1``, ``-2``, ... to the time until the name is new, and hands
it to Hydra as ``hydra.run.dir`` (``hydra.sweep.dir`` for ``-m``). A folder the user names with ``hydra.run.dir``
is used as given, but never one that already holds a run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime
from functools import partial
from pathlib import Path
from typing import Any

from dexspec.launch.jobs import (
    check_jobs,
    common_base,
    describe_error,
    expand_jobs,
    job_key,
    load_jobs,
    round_ranges,
    validate_jobs,
)
from dexspec.launch.preflight import (
    check_launcher,
    claim_folder,
    compose_hydra,
    folder_key,
    parse_n_jobs,
    resolve_named_folder,
    user_value,
)
from dexspec.launch.search import SearchTask, check_sweeper, is_search, register_sweeper, search_jobs
from dexspec.launch.sweep import write_manifest
from dexspec.schema import Spec
from dexspec.schema.compose import hydra_form
from dexspec.schema.errors import Problem
from dexspec.schema.loader import SpecError
from dexspec.schema.overrides import parse_overrides, quote_urls, spec_overrides, split_text

#: The names this module gave before `dexspec.launch.jobs` held them (kept for importers).
__all__ = ["expand_jobs", "job_key", "launch", "load_jobs", "round_ranges", "validate_jobs"]
_describe = describe_error

#: Run folders relative to the current directory, in Hydra's layout (the documented default of Hydra >= 1.2);
#: `launch` replaces them with a folder it created (the same name, plus -1, -2, ... if that is taken).
RUN_DIR = "outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}"
SWEEP_DIR = "outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}"
#: Packaged Hydra configs (launcher presets: hydra/launcher=slurm, local_parallel).
PACKAGED_CONF = "pkg://dexspec.conf"


@dataclass
class TrainTask:
    """Hydra's task function: one job -> one training run in Hydra's output folder.

    It carries the specs `load_jobs` already composed and validated (demo paths made absolute there), keyed
    by each job's overrides, so a job trains the very spec that was checked: Hydra composes its config again only
    for its own bookkeeping (the run folder, ``.hydra/``). A module-level dataclass (not a closure) so launchers
    that pickle the task (joblib/loky, submitit) can.
    """

    specs: dict[tuple[str, ...], Spec]
    quiet: bool = False
    threads: int | None = None  # simulation threads of a job whose spec leaves sim.threads unset (a sweep's share)

    def __call__(self, cfg: Any) -> dict:
        from hydra.core.hydra_config import HydraConfig

        from dexspec.launch.tasks import make_task, video_options
        from dexspec.runtime import trainer

        hydra_cfg = HydraConfig.get()
        run_dir = Path(hydra_cfg.runtime.output_dir)
        key = job_key(list(hydra_cfg.overrides.task))  # Hydra's own settings are no part of a job's key
        if key not in self.specs:
            raise RuntimeError(f"Hydra launched a job that was not validated: overrides {list(key)}")
        factory = make_task if self.threads is None else partial(make_task, threads=self.threads)
        try:
            spec = self.specs[key]
            return trainer.train(spec, run_dir, factory, resume=False, quiet=self.quiet, **video_options(spec))
        except BaseException as exc:
            exc.run_dir = run_dir  # type: ignore[attr-defined] - the CLI names the real folder (Hydra chose it)
            raise


def new_folder(root: Path, now: datetime | None = None) -> Path:
    """Create ``root/DATE/TIME`` (or ``TIME-1``, ``TIME-2``, ...) and return it; the name is new to this process.

    ``mkdir`` without ``exist_ok`` is atomic: of two processes asking for one name, one gets it and the other
    tries the next suffix.
    """
    now = now or datetime.now()
    base = root / now.strftime("%Y-%m-%d") / now.strftime("%H-%M-%S")
    base.parent.mkdir(parents=True, exist_ok=True)
    for n in range(100_000):
        candidate = base if n == 0 else base.with_name(f"{base.name}-{n}")
        try:
            candidate.mkdir()
        except FileExistsError:
            continue
        return candidate
    raise FileExistsError(f"{base}: no free run folder name")


def hydra_overrides(user: Sequence[str], spec_name: str, folders: dict[str, str] | None = None) -> list[str]:
    """Our defaults for Hydra's own config, placed before the user's so theirs win."""
    keys = {split_text(o)[1] for o in user}
    ours = {
        "hydra.run.dir": RUN_DIR,
        "hydra.sweep.dir": SWEEP_DIR,
        **(folders or {}),
        "hydra.sweep.subdir": "${hydra.job.num}",
        "hydra.job.chdir": "false",
        "hydra.job.name": spec_name,
        # The runtime writes its own train.log and progress; Hydra's console logging would echo every INFO line
        # of MuJoCo/absl/OpenGL and bind a handler to whatever stderr was at start-up (a closed capture in tests).
        "hydra/job_logging": "none",
        "hydra/hydra_logging": "none",
    }
    return [f"{k}={v}" for k, v in ours.items() if k not in keys] + list(user)


#: Launcher configs that run jobs in parallel processes on this machine (joblib/loky).
LOCAL_PARALLEL = ("joblib", "local_parallel")


def sweep_resources(overrides: Sequence[str], specs: Sequence[Spec]) -> tuple[int | None, list[str]]:
    """(simulation threads per job, Hydra overrides) so that a local parallel sweep never runs more simulation threads
    than this process's cores: ``hydra.launcher.n_jobs`` and ``sim.threads`` left unset by the user are chosen by
    ``dexspec.core.resources.sweep_plan``. Launchers that run elsewhere (SLURM, Ray) or one job at a time are left
    alone."""
    from dexspec.core.resources import available_cores, sweep_plan

    values = {o.key: o.value for o in parse_overrides(overrides) if o.value is not None}
    if values.get("hydra/launcher") not in LOCAL_PARALLEL:
        return None, []
    user_jobs = parse_n_jobs(values["hydra.launcher.n_jobs"]) if "hydra.launcher.n_jobs" in values else None
    fixed = {s.sim.threads for s in specs}
    spec_threads = fixed.pop() if len(fixed) == 1 else max((t for t in fixed if t), default=None)
    n_jobs, threads = sweep_plan(len(specs), available_cores(), user_jobs, spec_threads)
    return threads, ([] if user_jobs is not None else [f"hydra.launcher.n_jobs={n_jobs}"])


def _choose_folder(
    cfg: Any, overrides: Sequence[str], user: list[str], key: str, multirun: bool, resume_dir: Path | None
) -> tuple[Path, bool, list[str]]:
    """The run or sweep folder, whether dexspec created it, and the user's overrides without the folder key (Hydra
    is handed the folder resolved). A resumed search keeps its folder; no folder named gets a new dated one; a
    folder the user named is resolved as Hydra resolves it and claimed (new or empty) before anything is written."""
    if resume_dir is not None:
        folder, created = Path(resume_dir).resolve(), False
    elif user_value(overrides, key) is None:
        return new_folder(Path("outputs/multirun" if multirun else "outputs")), True, user
    else:
        folder = resolve_named_folder(cfg, multirun)
        created = claim_folder(folder, multirun)
    return folder, created, [o for o in user if split_text(o)[1] != key]


def _validated_jobs(spec_path: Path, overrides: Sequence[str], multirun: bool) -> tuple[bool, Any, Any, Any]:
    """Every job of the command composed and validated once, before Hydra starts: (is it an Optuna search, its
    fixed overrides, its dimensions, the loaded jobs). A search validates its probe jobs (every bound, every
    choice) before any trial; a bad override is one line, with no Hydra yet."""
    if not spec_path.is_file():
        raise SpecError([Problem("no such spec file", file=str(spec_path), line=0)], usage=True)
    search = multirun and is_search(overrides)
    fixed: Any = None
    dims: Any = []
    if search:
        fixed, dims, jobs = search_jobs([o.parsed for o in spec_overrides(overrides)])
    else:
        jobs = expand_jobs(quote_urls(round_ranges(overrides)), multirun)
    if multirun:
        check_launcher(overrides)
    return search, fixed, dims, check_jobs(spec_path, jobs)  # each job's spec: the one its run trains


def launch(
    spec_path: Path,
    overrides: Sequence[str],
    multirun: bool,
    quiet: bool = False,
    resume_dir: Path | None = None,
    allow_code_change: bool = False,
) -> list[Path]:
    """Validate every job, then run (or sweep) through Hydra. Returns the run folders, in job order.

    ``resume_dir``: go on with the Optuna search in that sweep folder (`dexspec.launch.sweep.resume_sweep` checked
    it matches); a grid sweep resumes without Hydra."""
    from hydra import version
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_config_search_path
    from hydra.core.config_search_path import SearchPathQuery
    from hydra.core.global_hydra import GlobalHydra

    spec_path = Path(spec_path).resolve()
    search, fixed, dims, loaded = _validated_jobs(spec_path, overrides, multirun)
    specs = {job.key: job.spec for job in loaded}

    version.setbase("1.3")
    search_path = create_config_search_path(f"file://{spec_path.parent}")
    search_path.append(provider="dexspec", path=PACKAGED_CONF, anchor=SearchPathQuery(provider="main"))
    GlobalHydra.instance().clear()
    hydra = Hydra.create_main_hydra2(task_name=spec_path.stem, config_search_path=search_path)
    threads, resources = sweep_resources(overrides, list(specs.values())) if multirun else (None, [])
    task: Any = TrainTask(specs=specs, quiet=quiet, threads=threads)
    if search:
        task = SearchTask(spec_path, fixed, [d.name for d in dims], quiet, threads, allow_code_change)
        register_sweeper()
    # Schema fields the YAML leaves to their defaults are set as Hydra adds keys (++); see compose.hydra_form. What
    # the jobs' compositions held before their overrides decides it: no composition of the spec only for this.
    user = hydra_form(overrides if search else round_ranges(overrides), spec_path.parent, common_base(loaded))
    key = folder_key(multirun)
    cfg = compose_hydra(hydra, spec_path.stem, resources + hydra_overrides(user, spec_path.stem), multirun, overrides)
    if search:
        check_sweeper(cfg)
    folder, created, user = _choose_folder(cfg, overrides, user, key, multirun, resume_dir)
    folders = {key: f"'{folder}'"}
    args = resources + hydra_overrides(user, spec_path.stem, folders)
    try:
        if multirun:  # what `dexspec run --resume SWEEP` needs to finish this sweep (dexspec.launch.sweep)
            if resume_dir is None:
                write_manifest(
                    folder,
                    spec_path,
                    overrides,
                    [list(j.overrides) for j in loaded],
                    list(specs.values()),
                    search=search,
                )
            results = hydra.multirun(config_name=spec_path.stem, task_function=task, overrides=args)
            returns = [r for batch in results for r in batch]
        else:
            returns = [hydra.run(config_name=spec_path.stem, task_function=task, overrides=args)]
        out: list[Path] = []
        for job in returns:
            _ = job.return_value  # re-raises a job's exception
            assert job.hydra_cfg is not None, "Hydra records the config of every job it ran"
            out.append(Path(job.hydra_cfg.hydra.runtime.output_dir))
        return out
    except Exception:
        if created:  # Hydra failed before using the folder made for it: leave no empty folder
            try:
                folder.rmdir()
            except OSError:
                pass  # not empty: it holds what the run wrote
        raise
    finally:
        GlobalHydra.instance().clear()
