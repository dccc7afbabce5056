"""`dexspec run` through Hydra: a spec file is a Hydra primary config, each run a Hydra job.

Why Hydra's own machinery (``Hydra.create_main_hydra2`` + ``run``/``multirun``) rather than our own loop: users get
the override grammar, config groups, ``-m`` sweeps, launcher plugins (joblib locally, submitit/ray on clusters) and
Hydra's run-folder layout with ``.hydra/`` exactly as every other Hydra app, so a sweep that outgrows this machine
runs unchanged on a cluster.

Every job of a sweep is validated against the pydantic schema (through ``dexspec.schema.loader.load_spec``) before
Hydra launches anything, so a typo in the third value of a sweep fails in a second, not after two trainings.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dexspec.schema import Spec
from dexspec.schema.errors import Problem
from dexspec.schema.loader import SpecError, load_spec

#: Run folders relative to the current directory, in Hydra's layout (the documented default of Hydra >= 1.2).
RUN_DIR = "outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}"
SWEEP_DIR = "outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}"
#: Packaged Hydra configs (launcher presets: hydra/launcher=slurm, ray, local_parallel).
PACKAGED_CONF = "pkg://dexspec.conf"


def parse_overrides(overrides: Sequence[str]) -> list[Any]:
    """Parse with Hydra's override grammar; a syntax error names the offending override."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import OverrideParseException

    parser = OverridesParser.create()
    parsed, errors = [], []
    for text in overrides:
        try:
            parsed.extend(parser.parse_overrides([text]))
        except OverrideParseException as exc:
            detail = str(exc).strip().splitlines()[-1] if str(exc).strip() else "syntax error"
            errors.append(
                Problem(f"cannot parse it ({detail}); expected KEY=VALUE, +KEY=VALUE or GROUP=OPTION", override=text)
            )
    if errors:
        raise SpecError(errors)
    return parsed


def is_hydra_override(override: Any) -> bool:
    """True for overrides of Hydra's own config (``hydra/launcher=joblib``, ``hydra.launcher.n_jobs=3``)."""
    key = override.key_or_group
    return key == "hydra" or key.startswith(("hydra.", "hydra/"))


def expand_jobs(overrides: Sequence[str], multirun: bool) -> list[list[str]]:
    """The spec overrides of each job Hydra will launch (Hydra's own overrides left out).

    For ``-m`` this is the cartesian product of the comma-separated sweeps, as Hydra's basic sweeper expands it.
    Without ``-m`` a sweep value is an error, as it is for Hydra.
    """
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    spec_overrides = [o for o in parse_overrides(overrides) if not is_hydra_override(o)]
    sweeps = [o for o in spec_overrides if o.is_sweep_override()]
    if not multirun:
        if sweeps:
            raise SpecError([Problem("a sweep (a,b,...) needs -m/--multirun", override=o.input_line) for o in sweeps])
        return [[o.input_line for o in spec_overrides]]
    bad = [o for o in sweeps if not o.is_discrete_sweep()]
    if bad:
        raise SpecError(
            [
                Problem("only comma-separated sweeps (a,b,c) are supported by the basic sweeper", override=o.input_line)
                for o in bad
            ]
        )
    (batch,) = BasicSweeper.split_arguments(spec_overrides, None)
    return [list(job) for job in batch]


def validate_jobs(spec_path: Path, jobs: Sequence[Sequence[str]], require_demos: bool = True) -> list[Spec]:
    """Validate every job; raise one SpecError holding the errors of all jobs (each job named when several).

    ``require_demos=False`` for reading specs back (diff, report): a moved demo file must not hide a run.
    """
    specs: list[Spec] = []
    found: dict[str, tuple[Problem, list[int]]] = {}  # one line per problem, listing the sweep jobs it affects
    for number, job in enumerate(jobs):
        try:
            spec = load_spec(spec_path, job, require_demos=require_demos)
            _check_hardware_port(spec)
            specs.append(spec)
        except SpecError as exc:
            for problem in exc.items:
                found.setdefault(str(problem), (problem, []))[1].append(number)
        except Exception as exc:  # anything else the loader lets through: still name the job, never a traceback
            problem = Problem(_describe(exc), file=str(spec_path), line=0)
            found.setdefault(str(problem), (problem, []))[1].append(number)
    if found:
        errors = []
        for problem, numbers in found.values():
            if len(jobs) > 1 and len(numbers) == len(jobs):
                problem = replace(problem, message=f"{problem.message} [all {len(jobs)} sweep jobs]")
            elif len(jobs) > 1:
                which = "; ".join(f"{n}: {' '.join(jobs[n]) or 'no overrides'}" for n in numbers)
                problem = replace(problem, message=f"{problem.message} [sweep job {which}]")
            errors.append(problem)
        raise SpecError(errors)
    return specs


def _check_hardware_port(spec: Spec) -> None:
    """An ``emulator://`` port URL is checked by the hardware backend's own parser before any run folder exists,
    so `dexspec run` refuses what `dexspec validate --hardware` refuses, with the same message."""
    if spec.backend == "hardware":
        from dexspec.hardware.faults import check_port

        check_port(spec)  # EmulatorURLError: reported by validate_jobs as a problem of the spec file


def _describe(exc: Exception) -> str:
    """One readable line for an exception that is not a SpecError (Hydra composition, pydantic)."""
    from pydantic import ValidationError

    if isinstance(exc, ValidationError):
        return "; ".join(f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in exc.errors())
    return " ".join(str(exc).split())


def spec_from_config(data: dict, spec_dir: Path) -> Spec:
    """The Spec of a composed job config: Hydra's node stripped, demo paths made absolute as load_spec does."""
    data = {k: v for k, v in data.items() if k != "hydra"}
    spec = Spec.model_validate(data)
    demos = spec.algorithm.dapg.demos
    if demos and not Path(demos).is_absolute():
        spec.algorithm.dapg.demos = str((spec_dir / demos).resolve())
    return spec


@dataclass
class TrainTask:
    """Hydra's task function: one job -> one training run in Hydra's output folder.

    A module-level dataclass (not a closure) so launchers that pickle the task (joblib/loky, submitit, ray) can.
    """

    spec_dir: str
    quiet: bool = False

    def __call__(self, cfg: Any) -> dict:
        from hydra.core.hydra_config import HydraConfig
        from omegaconf import OmegaConf

        from dexspec.launch.tasks import make_task
        from dexspec.runtime import trainer

        run_dir = Path(HydraConfig.get().runtime.output_dir)
        data = OmegaConf.to_container(cfg, resolve=True)
        spec = spec_from_config(data, Path(self.spec_dir))
        try:
            return trainer.train(spec, run_dir, make_task, resume=False, quiet=self.quiet)
        except Exception as exc:
            exc.run_dir = run_dir  # the CLI names the real folder in its hint (Hydra chose it; the caller cannot know)
            raise


def hydra_overrides(user: Sequence[str], spec_name: str) -> list[str]:
    """Our defaults for Hydra's own config, placed before the user's so theirs win."""
    keys = {o.split("=", 1)[0].lstrip("+~") for o in user}
    ours = {
        "hydra.run.dir": RUN_DIR,
        "hydra.sweep.dir": SWEEP_DIR,
        "hydra.sweep.subdir": "${hydra.job.num}",
        "hydra.job.chdir": "false",
        "hydra.job.name": spec_name,
        # The runtime writes its own train.log and progress; Hydra's console logging would echo every INFO line
        # of MuJoCo/absl/OpenGL and bind a handler to whatever stderr was at start-up (a closed capture in tests).
        "hydra/job_logging": "none",
        "hydra/hydra_logging": "none",
    }
    return [f"{k}={v}" for k, v in ours.items() if k not in keys] + list(user)


def launch(spec_path: Path, overrides: Sequence[str], multirun: bool, quiet: bool = False) -> list[Path]:
    """Validate every job, then run (or sweep) through Hydra. Returns the run folders, in job order."""
    from hydra import version
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_config_search_path
    from hydra.core.config_search_path import SearchPathQuery
    from hydra.core.global_hydra import GlobalHydra

    spec_path = Path(spec_path).resolve()
    if not spec_path.is_file():
        raise SpecError([Problem("no such spec file", file=str(spec_path), line=0)], usage=True)
    validate_jobs(spec_path, expand_jobs(overrides, multirun))

    version.setbase("1.3")
    search_path = create_config_search_path(f"file://{spec_path.parent}")
    search_path.append(provider="dexspec", path=PACKAGED_CONF, anchor=SearchPathQuery(provider="main"))
    GlobalHydra.instance().clear()
    hydra = Hydra.create_main_hydra2(task_name=spec_path.stem, config_search_path=search_path)
    task = TrainTask(spec_dir=str(spec_path.parent), quiet=quiet)
    args = hydra_overrides(overrides, spec_path.stem)
    try:
        if multirun:
            results = hydra.multirun(config_name=spec_path.stem, task_function=task, overrides=args)
            returns = [r for batch in results for r in batch]
        else:
            returns = [hydra.run(config_name=spec_path.stem, task_function=task, overrides=args)]
        for job in returns:
            _ = job.return_value  # re-raises a job's exception
        return [Path(job.hydra_cfg.hydra.runtime.output_dir) for job in returns]
    finally:
        GlobalHydra.instance().clear()
