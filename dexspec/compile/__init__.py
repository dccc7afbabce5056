"""The spec-to-simulation compiler: MuJoCo model, batched task, composer environment, gymnasium adapter.

``sim_task.SimVectorTask`` is the batched task the runtime trains on (through ``dexspec.launch.tasks.make_task``);
``model.build_mjcf`` / ``model.build_model`` assemble the
MJCF from the robot and object registries (contract in ``robots/base.py`` and ``objects/base.py``). Heavy imports
happen inside the functions so that importing this package stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dexspec.schema.models import Spec

__all__ = ["build_mjcf", "build_model", "build_env", "gym_env"]


def build_mjcf(spec: Spec):
    """The spec's assembled ``dm_control.mjcf.RootElement``."""
    from dexspec.compile.model import build_mjcf as _build

    return _build(spec)


def build_model(spec: Spec):
    """The spec's compiled ``mujoco.MjModel``."""
    from dexspec.compile.model import build_model as _build

    return _build(spec)


def build_env(spec: Spec, seed: int | None = None):
    """The spec's ``dm_control.composer.Environment`` (dm_env API; viewer-ready), same terms as the batched task."""
    from dexspec.compile.composer_env import build_env as _build

    return _build(spec, seed=seed)


def gym_env(spec: Spec, render_mode: str | None = None):
    """The spec's task as a ``gymnasium.Env`` (over ``build_env``)."""
    from dexspec.compile.gym_env import gym_env as _gym

    return _gym(spec, render_mode=render_mode)
