"""Spec -> simulated (MuJoCo) or hardware task.

``make_task(spec, num_envs)`` is what the runtime calls; ``model.build_mjcf`` / ``model.build_model`` assemble the
MJCF from the robot and object registries (contract in ``robots/base.py`` and ``objects/base.py``). Heavy imports
happen inside the functions so that importing this package stays cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dexspec.schema.models import Spec
    from dexspec.task import VectorTask

__all__ = ["make_task", "build_mjcf", "build_model", "build_env", "gym_env"]


def make_task(spec: Spec, num_envs: int, num_threads: int = 2) -> VectorTask:
    """The spec's task with ``num_envs`` episodes in lock-step.

    On hardware there is one robot: the task always has ``num_envs == 1`` whatever is asked, and callers batch by
    running ``ceil(n / task.num_envs)`` rounds (as the runtime's sampler does).
    """
    if spec.backend == "hardware":
        from .hardware import build_hardware_task

        return build_hardware_task(spec)
    from .sim_task import SimVectorTask

    return SimVectorTask(spec, num_envs=num_envs, num_threads=num_threads)


def build_mjcf(spec: Spec):
    """The spec's assembled ``dm_control.mjcf.RootElement``."""
    from .model import build_mjcf as _build

    return _build(spec)


def build_model(spec: Spec):
    """The spec's compiled ``mujoco.MjModel``."""
    from .model import build_model as _build

    return _build(spec)


def build_env(spec: Spec, seed: int | None = None):
    """The spec's ``dm_control.composer.Environment`` (dm_env API; viewer-ready), same terms as ``make_task``."""
    from .composer_env import build_env as _build

    return _build(spec, seed=seed)


def gym_env(spec: Spec, render_mode: str | None = None):
    """The spec's task as a ``gymnasium.Env`` (over ``build_env``)."""
    from .gym_env import gym_env as _gym

    return _gym(spec, render_mode=render_mode)
