"""``dexspec compile``: the exact model a spec's task simulates, as one self-contained MJCF file, and its numbers.

"Exact" means the model after the task's own post-compile edits: the action mode rewrites the actuators' gains,
biases and control ranges (``actions.configure_actuators``), so the exported file carries those values, not the
builders' position-mode defaults. The file is checked after writing: MuJoCo must load it and give the same sizes and
actuator parameters as the model the batched task runs. Randomized parameters are per episode and are not part of
the file (it holds their nominal values).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


class ExportError(RuntimeError):
    """The model cannot be written as one file, or the written file does not reproduce the task's model."""


def task_info(spec, task=None) -> dict:
    """Observation/action sizes, control rate, timestep, frame skip and model sizes of the spec's task."""
    from dexspec.compile.sim_task import SimVectorTask

    task = task or SimVectorTask(spec, num_envs=1, num_threads=1)
    m = task.model
    return {
        "spec": spec.name,
        "robot": spec.robot.type,
        "object": spec.object.type,
        "observation_size": task.observation_size,
        "observation_names": list(task.observation_names),
        "action_size": task.action_size,
        "action_names": list(task.info.robot.joint_names),
        "action_mode": spec.action.mode,
        "control_rate_hz": float(spec.robot.control_rate),
        "control_period_s": float(task.control_period),
        "timestep_s": float(task.info.timestep),
        "frame_skip": int(task.frame_skip),
        "horizon": int(spec.algorithm.horizon),
        "nq": int(m.nq),
        "nv": int(m.nv),
        "nu": int(m.nu),
        "nbody": int(m.nbody),
        "ngeom": int(m.ngeom),
        "reward_terms": list(task.reward_term_names),
    }


def export_mjcf(spec, out_path: str | Path) -> dict:
    """Write the spec's model to ``out_path`` (one file, no external assets); returns ``task_info``."""
    import mujoco

    from dexspec.compile.sim_task import SimVectorTask

    task = SimVectorTask(spec, num_envs=1, num_threads=1)
    root, m = task.info.root, task.model
    if root.get_assets():
        names = ", ".join(sorted(root.get_assets()))
        raise ExportError(f"the model of '{spec.name}' references asset files ({names}); cannot write one file")
    for name in task.info.actuator_names:
        element = root.find("actuator", name)
        if element is None:
            raise ExportError(f"actuator '{name}' of the compiled model is missing from the MJCF")
        i = m.actuator(name).id
        element.gainprm = m.actuator_gainprm[i].copy()
        element.biasprm = m.actuator_biasprm[i].copy()
        element.ctrlrange = m.actuator_ctrlrange[i].copy()
        element.forcerange = m.actuator_forcerange[i].copy()
        element.ctrllimited = "true" if m.actuator_ctrllimited[i] else "false"
        element.forcelimited = "true" if m.actuator_forcelimited[i] else "false"
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(root.to_xml_string())

    loaded = mujoco.MjModel.from_xml_path(str(out_path))
    for field in ("nq", "nv", "nu", "nbody", "ngeom", "neq"):
        if getattr(loaded, field) != getattr(m, field):
            have, want = getattr(loaded, field), getattr(m, field)
            raise ExportError(f"{out_path}: {field} is {have}, the task's model has {want}")
    for field in ("actuator_gainprm", "actuator_biasprm", "actuator_ctrlrange", "actuator_forcerange", "qpos0"):
        if not np.allclose(getattr(loaded, field), getattr(m, field), rtol=1e-9, atol=1e-12):
            raise ExportError(f"{out_path}: {field} differs from the task's model")
    if loaded.opt.timestep != m.opt.timestep:
        raise ExportError(f"{out_path}: timestep {loaded.opt.timestep} != {m.opt.timestep}")
    return task_info(spec, task)
