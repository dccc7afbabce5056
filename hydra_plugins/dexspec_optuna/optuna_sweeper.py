"""dexspec's Optuna sweeper for Hydra: ``hydra/sweeper=optuna`` (config: dexspec/conf/hydra/sweeper/optuna.yaml).

A Hydra plugin must live in the ``hydra_plugins`` namespace package for Hydra's plugin discovery to register it;
what a trial does (its seeds, its objective, the best spec) is dexspec's, in `dexspec.launch.search`. Why not
hydra-optuna-sweeper, and how a study persists and resumes: see that module's docstring.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.core.plugins import Plugins
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf

log = logging.getLogger(__name__)


class DexspecOptunaSweeper(Sweeper):
    """Optuna over Hydra jobs: one job per trial, the job's return value (a float) the trial's value.

    ``seeds``, ``metric`` and ``aggregate`` are read by the task function (dexspec.launch.search.SearchTask) from
    Hydra's config; they are fields here so that Hydra's config of the sweeper documents and checks them."""

    def __init__(
        self,
        n_trials: int = 20,
        n_jobs: int = 1,
        seeds: int = 2,
        metric: str = "env_steps_to_trained",
        aggregate: str = "median",
        direction: str = "minimize",
        storage: str | None = None,
        study_name: str | None = None,
        sampler_seed: int | None = 0,
        n_startup_trials: int = 3,
    ) -> None:
        self.n_trials, self.n_jobs = int(n_trials), max(1, int(n_jobs))
        self.seeds, self.metric, self.aggregate = seeds, metric, aggregate
        self.direction, self.storage, self.study_name = direction, storage, study_name
        self.sampler_seed, self.n_startup_trials = sampler_seed, int(n_startup_trials)
        self.config: DictConfig | None = None
        self.launcher: Any = None
        self.hydra_context: HydraContext | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.hydra_context, self.config = hydra_context, config
        self.launcher = Plugins.instance().instantiate_launcher(
            hydra_context=hydra_context, task_function=task_function, config=config
        )

    def sweep(self, arguments: list[str]) -> list[list[Any]]:
        import optuna

        from dexspec.launch.search import DEFAULT_DB, write_best_spec
        from dexspec.launch.search_space import check_settings, split_search
        from dexspec.schema.errors import Problem
        from dexspec.schema.loader import SpecError
        from dexspec.schema.overrides import spec_overrides

        assert self.config is not None and self.launcher is not None
        check_settings(self.metric, self.aggregate, self.seeds, self.direction)
        parsed = [o.parsed for o in spec_overrides(arguments)]  # the front door: Hydra's own settings left out
        fixed, dims = split_search(parsed)
        sweep_dir = Path(str(self.config.hydra.sweep.dir)).resolve()
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        sampler = optuna.samplers.TPESampler(seed=self.sampler_seed, n_startup_trials=self.n_startup_trials)
        storage = self.storage or f"sqlite:///{sweep_dir / DEFAULT_DB}"
        try:  # the storage is a file of the sweep folder (untrusted) or the user's URL: one line, not a traceback
            study = optuna.create_study(
                storage=storage,
                study_name=self.study_name or str(self.config.hydra.job.name),
                sampler=sampler,
                direction="maximize" if self.direction == "maximize" else "minimize",
                load_if_exists=True,
            )
        except Exception as exc:  # noqa: BLE001 - SQLAlchemy's and Optuna's errors, whatever their class
            detail = " ".join(str(exc).split())[:300]
            why = f"cannot open the Optuna study ({detail})"
            raise SpecError([Problem(why, override=f"hydra.sweeper.storage={storage}")]) from None
        distributions = {d.name: _distribution(d) for d in dims}
        returns: list[list[Any]] = []
        running = optuna.trial.TrialState.RUNNING
        for stale in study.get_trials(deepcopy=False, states=(running,)):  # left by a killed sweep: finish it
            returns.append(self._run(study, [(stale.number, stale.params)], fixed, dims))
        while (left := self.n_trials - _counted(study)) > 0:
            asked = [study.ask(distributions) for _ in range(min(self.n_jobs, left))]
            returns.append(self._run(study, [(t.number, t.params) for t in asked], fixed, dims))
        best = _best(study)
        if best is not None:
            path = write_best_spec(sweep_dir, best.number, float(best.value), best.params)
            log.info("best trial %d: %s -> %s", best.number, best.value, path)
        return returns

    def _run(
        self, study: Any, trials: list[tuple[int, dict[str, Any]]], fixed: list[str], dims: list[Any]
    ) -> list[Any]:
        """Launch the trials' jobs (folder SWEEP/<trial number>) and tell Optuna each result; a failed job is
        told FAIL and re-raised, so the sweep stops as Hydra's basic sweeper does. Trials with consecutive
        numbers go to the launcher as one batch (parallel under joblib); its job numbers are the trial numbers."""
        import optuna

        results: list[Any] = []
        start = 0
        while start < len(trials):
            end = start + 1
            while end < len(trials) and trials[end][0] == trials[end - 1][0] + 1:
                end += 1
            batch = trials[start:end]
            jobs = [fixed + [f"{d.key}={_spelt(params[d.name])}" for d in dims] for _, params in batch]
            launched = self.launcher.launch(jobs, initial_job_idx=batch[0][0])
            for (number, _), result in zip(batch, launched, strict=True):
                try:
                    value = result.return_value
                except Exception:
                    study.tell(number, state=optuna.trial.TrialState.FAIL)
                    raise
                study.tell(number, float(value))
                results.append(result)
            start = end
        return results


def _distribution(d: Any) -> Any:
    from optuna.distributions import CategoricalDistribution, FloatDistribution, IntDistribution

    if d.kind == "categorical":
        return CategoricalDistribution(list(d.choices))
    if d.kind == "int":
        return IntDistribution(int(d.low), int(d.high), log=d.log, step=int(d.step or 1))
    return FloatDistribution(float(d.low), float(d.high), log=d.log, step=d.step)


def _spelt(value: Any) -> str:
    """A parameter's value as a Hydra override value (a float by repr, which reads back as the same float)."""
    return repr(value) if isinstance(value, float) else str(value)


def _counted(study: Any) -> int:
    """Trials that count towards n_trials: completed and pruned (a failed trial is asked again)."""
    import optuna

    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)
    return len(study.get_trials(deepcopy=False, states=states))


def _best(study: Any) -> Any:
    import optuna

    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    return study.best_trial if done else None
