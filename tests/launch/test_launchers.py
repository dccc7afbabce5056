"""Launcher configs for joblib (local) and submitit (SLURM, local) resolve into what each plugin expects."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from conftest import REPO

CONF = REPO / "dexspec" / "conf" / "hydra" / "launcher"


def _hydra_cfg(overrides: list[str]):
    from hydra import version
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_config_search_path
    from hydra.core.config_search_path import SearchPathQuery
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    from dexspec.launch.hydra_app import PACKAGED_CONF, hydra_overrides

    version.setbase("1.3")
    path = create_config_search_path(f"file://{REPO / 'specs'}")
    path.append(provider="dexspec", path=PACKAGED_CONF, anchor=SearchPathQuery(provider="main"))
    GlobalHydra.instance().clear()
    try:
        hydra = Hydra.create_main_hydra2("valve_npg", path)
        cfg = hydra.compose_config("valve_npg", hydra_overrides(overrides, "valve_npg"), run_mode=RunMode.MULTIRUN)
        return cfg
    finally:
        GlobalHydra.instance().clear()


def test_joblib_launcher_resolves_and_instantiates() -> None:
    from hydra.utils import instantiate

    cfg = _hydra_cfg(["hydra/launcher=joblib", "hydra.launcher.n_jobs=3"])
    assert cfg.hydra.launcher._target_.endswith("JoblibLauncher")
    launcher = instantiate(cfg.hydra.launcher)
    assert launcher.joblib["n_jobs"] == 3
    preset = _hydra_cfg(["hydra/launcher=local_parallel"])
    assert preset.hydra.launcher._target_.endswith("JoblibLauncher") and preset.hydra.launcher.n_jobs == 3


def test_submitit_slurm_preset_resolves_and_instantiates() -> None:
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    from hydra.utils import instantiate

    cfg = _hydra_cfg(["hydra/launcher=slurm", "hydra.launcher.partition=gpu"])
    launcher_cfg = cfg.hydra.launcher
    assert launcher_cfg._target_ == "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher"
    assert launcher_cfg.partition == "gpu" and launcher_cfg.cpus_per_task == 2 and launcher_cfg.timeout_min == 120
    assert launcher_cfg.submitit_folder.startswith("outputs/multirun/")  # interpolated from our sweep dir
    launcher = instantiate(launcher_cfg)  # builds the launcher; submits nothing until launch()
    assert launcher.params["partition"] == "gpu"


def test_documented_launcher_commands_exist_in_the_docs() -> None:
    docs = (REPO / "docs" / "ablations.md").read_text()
    for needle in ("hydra/launcher=joblib", "hydra/launcher=slurm", "hydra/launcher=submitit_local"):
        assert needle in docs
    preset = yaml.safe_load((CONF / "slurm.yaml").read_text())
    for field_name in set(preset) - {"defaults"}:  # every field of the SLURM preset is documented
        assert f"`{field_name}`" in docs, field_name
    assert "Ray is not supported" in docs


@pytest.mark.slow
def test_submitit_local_runs_a_two_job_sweep_end_to_end(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A real job engine: submitit's local executor runs each job in its own process (real, tiny trainings);
    its logs land in the sweep's .submitit/JOBID/ and the run folders are where `dexspec report` reads them."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher", reason="needs the [cluster] extra")
    import os
    import subprocess
    import sys

    # A separate process, as a user runs it: submitit's executor and Hydra's job runner rebind the standard streams,
    # which must not leak into pytest's capture.
    monkeypatch.chdir(tmp_path)
    tiny = ["algorithm.iterations=1", "algorithm.trajectories_per_iter=2", "algorithm.horizon=4"]
    args = ["run", str(REPO / "specs" / "valve_npg.yaml"), "-m", "seed=0,1", "hydra/launcher=submitit_local"]
    cli = [sys.executable, "-c", "from dexspec.cli import main; main()"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    run_args = [*cli, *args, *tiny, "evaluation.rollouts=1", "--quiet"]
    result = subprocess.run(run_args, capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stdout + result.stderr
    runs = [Path(line.split(": ", 1)[1]) for line in result.stdout.splitlines() if line.startswith("run folder")]
    assert [r.name for r in runs] == ["0", "1"]
    sweep = runs[0].parent
    for run in runs:
        assert json.loads((run / "summary.json").read_text())["finished"] is True
        assert yaml.safe_load((run / ".hydra" / "hydra.yaml").read_text())["hydra"]["launcher"]["_target_"].endswith(
            "LocalLauncher"
        )
    logs = sorted(sweep.glob(".submitit/*/*_log.out"))
    assert len(logs) == 2 and len(sorted(sweep.glob(".submitit/*/*_result.pkl"))) == 2
    report = subprocess.run(
        [*cli, "report", str(sweep), "--out", str(tmp_path / "report")], capture_output=True, env=env
    )
    assert report.returncode == 0, report.stderr
    assert (tmp_path / "report" / "report.md").is_file()
