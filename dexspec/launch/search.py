"""Hyperparameter search: `dexspec run SPEC -m hydra/sweeper=optuna 'algorithm.step_size=interval(0.01,0.2)'`.

Why a dexspec sweeper (``hydra_plugins.dexspec_optuna``) and not hydra-optuna-sweeper: that plugin pins optuna<3
(2.10, whose RDB storage predates SQLAlchemy 2), runs one job per trial with no seeds, counts ``n_trials`` afresh on
every start (a resumed study would run them all again) and leaves a killed trial RUNNING forever. This one is a
Hydra sweeper through Hydra's public plugin API (`hydra.plugins.sweeper.Sweeper`, the configured launcher from
`hydra.core.plugins.Plugins`), with the same config names (``n_trials``, ``storage``, ``study_name``,
``direction``) and the same override grammar, plus:

- each trial is one Hydra job, ``SWEEP/N`` (N = the trial's number), training ``seeds`` seeds one after another,
  each a real dexspec run folder ``SWEEP/N/seed-S``; the job returns the trial's objective, a float: the
  ``metric`` of every seed's summary.json aggregated by ``aggregate`` (`dexspec.launch.search_space`);
- the study lives in the sweep folder (``sqlite:///SWEEP/optuna.db`` unless ``storage`` says otherwise), so
  ``optuna-dashboard sqlite:///SWEEP/optuna.db`` shows it, and `dexspec run --resume SWEEP` goes on: completed
  trials are kept, a trial the kill left RUNNING is finished in its own folder with the same parameters (its
  finished seeds reused, an interrupted seed resumed from its checkpoint), and only the missing trials are asked;
- the best trial's spec is written to ``SWEEP/best_spec.yaml`` (its first seed's spec.yaml: `dexspec validate`
  and `dexspec run` take it as is).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from dexspec.launch.search_space import Dimension, aggregate, check_settings, seed_value, split_search
from dexspec.runtime.run_folder import atomic_write_text, refuse_links
from dexspec.schema.errors import Problem
from dexspec.schema.json_text import dumps as strict_json
from dexspec.schema.loader import SpecError
from dexspec.schema.overrides import parse_overrides

BEST_SPEC = "best_spec.yaml"
DEFAULT_DB = "optuna.db"
OBJECTIVE = "objective.json"


def is_search(overrides: Sequence[str]) -> bool:
    """True when the user picked this sweeper (``hydra/sweeper=optuna``)."""
    from dexspec.launch.preflight import user_value

    return (user_value(overrides, "hydra/sweeper") or "").strip() == "optuna"


def register_sweeper() -> None:
    """Register the sweeper with Hydra through its public ``Plugins.register``: Hydra's discovery walks the
    ``hydra_plugins`` namespace with pkgutil, which cannot list a package served by setuptools' editable finder
    (``pip install -e .``); an installed wheel is found either way. One line if Optuna is missing."""
    import importlib.util

    from hydra.core.plugins import Plugins

    if importlib.util.find_spec("optuna") is None:
        why = "the Optuna sweeper needs optuna; pip install -e '.[search]'"
        raise SpecError([Problem(why, override="hydra/sweeper=optuna")])
    from hydra_plugins.dexspec_optuna.optuna_sweeper import DexspecOptunaSweeper

    Plugins.instance().register(DexspecOptunaSweeper)


def check_sweeper(cfg: Any) -> None:
    """The sweeper's fields as Hydra composed them, checked before the sweep folder is claimed (one line each)."""
    sweeper = cfg.hydra.sweeper
    check_settings(sweeper.metric, sweeper.aggregate, sweeper.seeds, sweeper.direction)


def search_jobs(parsed_spec_overrides: Sequence[Any]) -> tuple[list[str], list[Dimension], list[list[str]]]:
    """(fixed overrides, dimensions, probe jobs to validate) of a search; one line when nothing is searched."""
    from dexspec.launch.search_space import probe_jobs

    fixed, dims = split_search(parsed_spec_overrides)
    if not dims:
        why = "hydra/sweeper=optuna needs a searched field, e.g. 'algorithm.step_size=interval(0.01,0.2)'"
        raise SpecError([Problem(why, override="hydra/sweeper=optuna")])
    return fixed, dims, probe_jobs(fixed, dims)


@dataclass
class SearchTask:
    """Hydra's task function for one trial: train its seeds in ``TRIAL/seed-S`` and return the objective.

    The trial's spec is composed and validated here from the user's fixed overrides plus the values the sweeper
    chose (its probe jobs were validated before the first trial). A seed whose summary.json says finished is read,
    not trained again; one with a folder is resumed (from its checkpoint, or over from its spec.yaml)."""

    spec_path: Path
    fixed: list[str]  # the user's spec overrides that are not searched, as the user wrote them
    names: list[str]  # the searched fields
    quiet: bool = False
    threads: int | None = None
    allow_code_change: bool = False

    def __call__(self, cfg: Any) -> float:
        from hydra.core.hydra_config import HydraConfig

        hydra_cfg = HydraConfig.get()
        trial_dir = Path(hydra_cfg.runtime.output_dir)
        chosen = {}
        for override in parse_overrides(hydra_cfg.overrides.task):
            if override.key in self.names and override.value is not None:
                chosen[override.key] = override.value
        settings = hydra_cfg.sweeper
        try:
            return self.run_trial(trial_dir, chosen, settings.seeds, settings.metric, settings.aggregate)
        except BaseException as exc:
            exc.run_dir = trial_dir  # type: ignore[attr-defined] - the CLI names the trial's folder
            raise

    def run_trial(self, trial_dir: Path, chosen: dict[str, str], seeds: int, metric: str, how: str) -> float:
        """Train (or reuse) each seed of the trial; write TRIAL/objective.json; return the aggregate."""
        from dexspec.launch.jobs import validate_jobs
        from dexspec.launch.tasks import make_task, video_options
        from dexspec.runtime import trainer

        check_settings(metric, how, seeds)
        (spec,) = validate_jobs(self.spec_path, [self.fixed + [f"{k}={v}" for k, v in chosen.items()]])
        factory = make_task if self.threads is None else partial(make_task, threads=self.threads)
        values: dict[str, float] = {}
        for seed in range(spec.seed, spec.seed + seeds):
            folder = trial_dir / f"seed-{seed}"
            seed_spec = spec.model_copy(update={"seed": seed})
            summary = _finished_summary(folder)
            if summary is None:
                refuse_links(folder)
                resume = folder.is_dir()  # from its checkpoint, or over from its spec.yaml (killed before one)
                summary = trainer.train(
                    seed_spec,
                    folder.resolve(),
                    factory,
                    resume,
                    self.quiet,
                    allow_code_change=self.allow_code_change,
                    video=video_options(seed_spec).get("video"),  # logging.video's confirmation videos, as any run
                )
            try:
                values[str(seed)] = seed_value(summary, seed_spec, metric)
            except ValueError as exc:
                raise SpecError([Problem(str(exc), file=str(folder / "summary.json"), line=0)]) from None
        objective = aggregate(list(values.values()), how)
        record = {"params": chosen, "metric": metric, "aggregate": how, "seeds": values, "objective": objective}
        atomic_write_text(trial_dir / OBJECTIVE, strict_json(record, indent=2) + "\n")
        return objective


def _finished_summary(folder: Path) -> dict[str, Any] | None:
    """The seed's summary.json if it records a finished run (an untrusted file: anything else is None, and the
    seed is trained or resumed)."""
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return summary if isinstance(summary, dict) and summary.get("finished") is True else None


def write_best_spec(sweep_dir: Path, number: int, value: float, params: dict[str, Any]) -> Path:
    """SWEEP/best_spec.yaml: the best trial's first seed's spec.yaml, headed by where it came from."""
    trial = sweep_dir / str(number)
    seeds = sorted(trial.glob("seed-*/spec.yaml"), key=lambda p: int(p.parent.name.split("-", 1)[1]))
    if not seeds:
        raise SpecError([Problem("the best trial left no spec.yaml", file=str(trial), line=0)])
    shown = ", ".join(f"{k}={v}" for k, v in params.items())
    header = f"# best trial {number} of {sweep_dir}: objective {value!r} ({shown}); from {seeds[0]}\n"
    out = sweep_dir / BEST_SPEC
    atomic_write_text(out, header + seeds[0].read_text(encoding="utf-8"))
    return out
