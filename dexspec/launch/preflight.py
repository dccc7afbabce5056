"""What `launch` checks and decides before anything is written: Hydra's own overrides, the launcher, the folder.

Every refusal here is one line, and comes before a run or sweep folder exists (issue #23): a folder the user names is
resolved as Hydra would resolve it and used only if it is new or empty (`claim_folder`); Hydra's config is composed
once up front, so an override Hydra refuses is not a traceback after the folder was made (`compose_hydra`); and a
launcher that cannot work on this machine (SLURM without ``srun``, a plugin not installed) says what is missing
(`check_launcher`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dexspec.schema.errors import Problem
from dexspec.schema.loader import SpecError
from dexspec.schema.overrides import is_hydra_key, split_text


def user_value(user: Sequence[str], key: str) -> str | None:
    """The value the user gave ``key`` (the last override of it), quotes stripped; None if not given."""
    found = None
    for override in user:
        _, name, value = split_text(override)
        if name == key:
            found = (value or "").strip("'\"")
    return found


def folder_key(multirun: bool) -> str:
    return "hydra.sweep.dir" if multirun else "hydra.run.dir"


def compose_hydra(hydra: Any, config_name: str, args: Sequence[str], multirun: bool, user: Sequence[str] = ()) -> Any:
    """Hydra's config for these overrides, composed once before any folder exists: an override of Hydra's own
    config that Hydra refuses (``hydra.launcher.n_jobs=abc`` with no launcher that has it) is one line here, not a
    traceback after the run or sweep folder was made."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from dexspec.launch.jobs import describe_error

    try:
        cfg = hydra.compose_config(
            config_name,
            list(args),
            run_mode=RunMode.MULTIRUN if multirun else RunMode.RUN,
            with_log_configuration=False,
        )
    except Exception as exc:  # noqa: BLE001 - Hydra's composition errors, whatever their class: one line
        named = " ".join(o for o in user if is_hydra_key(split_text(o)[1])) or "Hydra's config"
        raise SpecError([Problem(f"Hydra refuses it: {describe_error(exc)}", override=named)]) from None
    HydraConfig.instance().set_config(cfg)  # for ${hydra:...} in the folder's name
    return cfg


def resolve_named_folder(cfg: Any, multirun: bool) -> Path:
    """The folder ``hydra.run.dir`` (``hydra.sweep.dir``) names once Hydra has interpolated it: the decision to run
    there is taken on the folder Hydra would really use (``'<a run>${oc.env:NOPE,}'`` is that run), and `launch`
    then hands Hydra the resolved path, so a ``${now:...}`` cannot move to another second in between."""
    from omegaconf import OmegaConf

    from dexspec.launch.jobs import describe_error

    key = folder_key(multirun)
    try:
        value = OmegaConf.select(cfg, key)
    except Exception as exc:  # noqa: BLE001 - an unresolvable interpolation, whatever OmegaConf calls it: one line
        raise SpecError([Problem(f"cannot resolve it ({describe_error(exc)})", override=key)]) from None
    if not isinstance(value, str) or not value.strip():
        raise SpecError([Problem(f"expected a folder, got {value!r}", override=key)])
    return Path(value)


def claim_folder(folder: Path, multirun: bool) -> bool:
    """Decide to run (or sweep) in the folder the user named, before anything is written there: it must be new or
    empty. A folder holding a run, a sweep or anything else is refused with one line (Hydra would write its
    ``.hydra/`` and the run its files over what is there). Returns whether the folder was created here."""
    from dexspec.launch.sweep import MANIFEST
    from dexspec.runtime.run_folder import RunFolderError

    try:
        folder.parent.mkdir(parents=True, exist_ok=True)
        folder.mkdir()
        return True
    except FileExistsError:
        pass
    except OSError as exc:
        raise RunFolderError(f"{folder}: cannot create it ({exc.strerror or exc})") from None
    if folder.is_symlink():
        raise RunFolderError(f"{folder}: is a symbolic link; name the folder it points to (new or empty)")
    if not folder.is_dir():
        raise RunFolderError(f"{folder}: exists and is not a folder; name a new or empty folder")
    held = sorted(entry.name for entry in folder.iterdir())
    if not held:
        return False
    if (folder / MANIFEST).exists():
        raise RunFolderError(f"{folder} already holds a sweep; finish it with `dexspec run --resume {folder}`")
    if (folder / "spec.yaml").exists():
        raise RunFolderError(f"{folder} already holds a run; resume it with `dexspec run --resume {folder}`")
    what = "sweep" if multirun else "run"
    shown = ", ".join(held[:5]) + (", ..." if len(held) > 5 else "")
    raise RunFolderError(f"{folder}: not empty ({shown}); a new {what} goes into a new or empty folder")


def parse_n_jobs(text: str) -> int:
    """``hydra.launcher.n_jobs`` as joblib takes it: a whole number (-1: every core), else one line."""
    try:
        return int(text.strip("'\""))
    except ValueError:
        why = "expected a whole number of parallel jobs (e.g. 4; -1: every core)"
        raise SpecError([Problem(why, override=f"hydra.launcher.n_jobs={text}")]) from None


#: Launchers that submit to SLURM, and what they need on this machine.
SLURM = ("slurm", "submitit_slurm")


def check_launcher(overrides: Sequence[str]) -> None:
    """A launcher that cannot work here is one line before any folder exists, not a traceback from its plugin after
    the sweep folder was made: its plugin must be installed, and SLURM needs ``srun`` on the PATH."""
    import importlib.util
    import shutil

    from dexspec.launch.hydra_app import LOCAL_PARALLEL

    launcher = (user_value(overrides, "hydra/launcher") or "").strip()
    if not launcher:
        return
    override = f"hydra/launcher={launcher}"
    plugin, package = (
        ("hydra_plugins.hydra_submitit_launcher", "hydra-submitit-launcher (pip install -e '.[cluster]')")
        if launcher in (*SLURM, "submitit_local")
        else ("hydra_plugins.hydra_joblib_launcher", "hydra-joblib-launcher")
        if launcher in LOCAL_PARALLEL
        else (None, None)
    )
    if plugin is not None and importlib.util.find_spec(plugin) is None:
        raise SpecError([Problem(f"the launcher's plugin is not installed; pip install {package}", override=override)])
    if launcher in SLURM and shutil.which("srun") is None:
        raise SpecError(
            [
                Problem(
                    "SLURM's srun is not on the PATH: run the sweep on a SLURM login node, or on this machine with "
                    "hydra/launcher=local_parallel (jobs in parallel) or no launcher (one job at a time)",
                    override=override,
                )
            ]
        )
