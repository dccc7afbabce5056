"""Launcher configs for joblib (local), submitit (SLURM) and ray resolve into what each plugin expects."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import REPO
from omegaconf import OmegaConf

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
    assert launcher_cfg.partition == "gpu" and launcher_cfg.cpus_per_task == 4 and launcher_cfg.timeout_min == 120
    assert launcher_cfg.submitit_folder.startswith("outputs/multirun/")  # interpolated from our sweep dir
    launcher = instantiate(launcher_cfg)  # builds the launcher; submits nothing until launch()
    assert launcher.params["partition"] == "gpu"


# hydra-ray-launcher is not installable here without downgrading cloudpickle (it pins ray's older one), so this
# mirrors the plugin's RayLauncherConf (hydra_plugins/hydra_ray_launcher/_config.py, plugin 1.2) as a structured
# schema: merging our preset into it fails on any key or type the plugin would reject.
@dataclass
class RayConf:
    init: dict[str, Any] = field(default_factory=lambda: {"address": None})
    remote: dict[str, Any] = field(default_factory=dict)


@dataclass
class RayLauncherConf:
    _target_: str = "hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher"
    ray: RayConf = field(default_factory=RayConf)


def test_ray_preset_matches_the_plugin_structure() -> None:
    preset = yaml.safe_load((CONF / "ray_cluster.yaml").read_text())
    assert preset.pop("defaults") == ["ray", "_self_"]  # extends the plugin's own hydra/launcher=ray
    schema = OmegaConf.structured(RayLauncherConf)
    merged = OmegaConf.merge(schema, preset)
    assert merged.ray.init.address == "auto"
    assert merged.ray.remote.num_cpus == 2 and merged.ray.remote.max_calls == 1
    with pytest.raises(Exception):  # noqa: B017 - a wrong key is rejected by the structure, as the plugin would
        OmegaConf.merge(schema, {"ray": {"inti": {}}})


def test_documented_launcher_commands_exist_in_the_docs() -> None:
    docs = (REPO / "docs" / "ablations.md").read_text()
    for needle in ("hydra/launcher=joblib", "hydra/launcher=slurm", "hydra/launcher=ray_cluster"):
        assert needle in docs
    assert Path(CONF / "slurm.yaml").is_file()
