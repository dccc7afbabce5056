"""``WarpVectorTask``: the batched task on MuJoCo Warp (``sim.engine: warp``), N worlds of one compiled spec.

The same compiled ``MjModel`` (``model.py``, actuators configured by ``BatchedTask``) is put on the Warp device
once; ``sim.device`` picks the CPU or a CUDA GPU. Everything above the physics is ``batched.BatchedTask``'s, shared
with the C engine: task core, resets, start-angle draw, the profile-velocity set point of every physics step. The
physics of one control step is one Warp graph, captured on the first step and replayed after: copy this physics
step's controls into ``ctrl``, ``mujoco_warp.step``, record ``qpos``, ``frame_skip`` times, then the kinematics the
site terms read. Controls reach the device once per control step, readings come back once.

Randomization (``randomize.py``) writes per-world model fields: the fields it randomizes are put on the device
with one row per world (``put_model(batch_sizes=...)``) and uploaded after each draw.

MuJoCo Warp computes in float32 and has its own collision pipeline, so trajectories agree with the C engine's to a
tolerance (``tests/compile/test_warp_task.py`` states it), not bit for bit. What it cannot simulate is refused by
``dexspec validate`` (``schema/semantic.py``: foam spokes). ``warp`` and ``mujoco_warp`` are imported only here,
only when the engine is chosen: the default install does not need them (``pip install 'dexspec[warp]'``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dexspec.compile.batched import BatchedTask
from dexspec.compile.model import ModelInfo
from dexspec.compile.randomize import Randomizer
from dexspec.core.actions import PD_MODES
from dexspec.core.task import TaskError

# Contacts and constraint rows allocated per world. The shipped specs peak at 7 contacts and 42 constraint rows in
# the C engine; MuJoCo Warp's defaults for these models (48 / 64) leave too little room for a hand pressing an object.
# An overflow drops constraints silently in the physics, so it is counted in ``warnings`` (as the C engine counts
# its own), and a test keeps it at zero.
NCONMAX = 48
NJMAX = 128


def import_warp():
    """(warp, mujoco_warp), or a one-line `TaskError` naming the extra to install."""
    try:
        import warp as wp

        # no start-up banner or per-kernel compile lines in the middle of a progress bar; warnings still show
        wp.config.log_level = max(wp.config.log_level, wp.LOG_WARNING)
        import mujoco_warp as mjw
    except ImportError as err:
        raise TaskError(
            f"sim.engine: 'warp' needs MuJoCo Warp, which is not installed ({err.name} missing): "
            "pip install 'dexspec[warp]'"
        ) from err
    return wp, mjw


class _WorldFields:
    """What ``Randomizer`` needs of an engine: ``nsim`` and (N, ...) host arrays of the per-world model fields it
    randomizes, uploaded to the device by ``upload`` after each draw."""

    def __init__(self, model, nsim: int):
        self.model, self.nsim = model, nsim
        self.host: dict[str, np.ndarray] = {}

    def expand(self, name: str) -> np.ndarray:
        nominal = np.asarray(getattr(self.model, name), dtype=float)
        self.host[name] = np.repeat(nominal[None], self.nsim, axis=0)
        return self.host[name]

    def upload(self, device_model) -> None:
        for name, values in self.host.items():
            getattr(device_model, name).assign(values.astype(np.float32))


class WarpVectorTask(BatchedTask):
    """The batched simulated task on MuJoCo Warp (implements ``dexspec.core.task.VectorTask``)."""

    engine = "warp"

    def __init__(self, spec, num_envs: int, info: ModelInfo | None = None, device: str | None = None):
        wp, mjw = import_warp()
        super().__init__(spec, num_envs, info)
        self._wp, self._mjw = wp, mjw
        self.device = device or spec.sim.device
        if self.device == "cuda" and wp.get_cuda_device_count() == 0:
            raise TaskError("sim.device: 'cuda' but Warp finds no CUDA device (no GPU or driver); use sim.device=cpu")
        m = self.model
        self._fields = _WorldFields(m, num_envs)
        self.randomizer = Randomizer(spec, m, self._fields, self.act_ids, self.mode in PD_MODES)
        n, fs = num_envs, self.frame_skip
        with wp.ScopedDevice(self.device):
            self.wmodel = mjw.put_model(m, batch_sizes={name: n for name in self._fields.host})
            self.data: Any = mjw.make_data(
                m,
                nworld=n,
                nconmax=NCONMAX,
                njmax=NJMAX,
            )
            self._ctrl_seq = wp.zeros((fs, n, m.nu), dtype=wp.float32)  # each physics step's controls
            self._trace = wp.zeros((fs, n, m.nq), dtype=wp.float32)  # qpos after each physics step
        self._ctrl = np.zeros((n, m.nu))  # the controls held now (host copy)
        self._qpos0 = m.qpos0.copy()
        self._qpos0[self.qpos_idx] = self.info.robot.default_qpos
        self._graph = None
        # compile every kernel now (seconds on a CPU, once per model and machine: Warp caches them on disk), not in
        # the first step of a training iteration; the state is reset before any episode anyway
        self._control_step()
        wp.synchronize_device(self.device)

    def close(self) -> None:
        self._graph = None
        self.data = None

    # ------------------------------------------------------------ engine hooks

    def _randomize(self, rng: np.random.Generator) -> None:
        assert self.randomizer is not None
        self.randomizer.apply(rng)
        with self._wp.ScopedDevice(self.device):
            self._fields.upload(self.wmodel)

    def _restore(self, angle: np.ndarray) -> None:
        qpos = np.repeat(self._qpos0[None], self.num_envs, axis=0)
        qpos[:, self.obj_qpos] = angle
        with self._wp.ScopedDevice(self.device):
            # time, velocities, warm start, controls, applied forces, equality activity, overflow flags
            self._mjw.reset_data(self.wmodel, self.data)
            self.data.qpos.assign(qpos.astype(np.float32))

    def _set_controls(self, controls: np.ndarray) -> None:
        self._ctrl[:] = 0.0
        self._ctrl[:, self.act_ids] = controls
        with self._wp.ScopedDevice(self.device):
            self.data.ctrl.assign(self._ctrl.astype(np.float32))

    def _advance(self, controls: np.ndarray, record: bool) -> np.ndarray | None:
        seq = np.repeat(self._ctrl[None], self.frame_skip, axis=0)  # (frame_skip, N, nu)
        if controls.ndim == 3:  # a set point per physics step
            seq[:, :, self.act_ids] = controls.transpose(1, 0, 2)
            self._ctrl[:, self.act_ids] = controls[:, -1]
        else:
            seq[:, :, self.act_ids] = controls[None]
            self._ctrl[:, self.act_ids] = controls
        wp = self._wp
        with wp.ScopedDevice(self.device):
            self._ctrl_seq.assign(seq.astype(np.float32))
            if self._graph is None:
                with wp.ScopedCapture() as capture:
                    self._control_step()
                self._graph = capture.graph
            wp.capture_launch(self._graph)
        if not record:
            return None
        return self._trace.numpy().transpose(1, 0, 2).astype(float)

    def _control_step(self) -> None:
        """The device work of one control step (captured into the graph): frame_skip physics steps."""
        wp, mjw = self._wp, self._mjw
        for k in range(self.frame_skip):
            wp.copy(self.data.ctrl, self._ctrl_seq[k])
            mjw.step(self.wmodel, self.data)
            wp.copy(self._trace[k], self.data.qpos)
        if self._has_sites:
            mjw.kinematics(self.wmodel, self.data)

    def _forward(self) -> None:
        with self._wp.ScopedDevice(self.device):
            self._mjw.kinematics(self.wmodel, self.data)

    def _readings(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
        """(qpos, qvel, object angle, sites) of every world, float64 copies of the device's float32 state."""
        qpos = self.data.qpos.numpy().astype(float)
        qvel = self.data.qvel.numpy().astype(float)
        sites = {}
        if self._site_ids:
            xpos = self.data.site_xpos.numpy().astype(float)
            sites = {r: xpos[:, i] for r, i in self._site_ids.items()}
        return qpos[:, self.qpos_idx], qvel[:, self.dof_idx], qpos[:, self.obj_qpos], sites

    @property
    def warnings(self) -> int:
        """Worlds whose contact or constraint buffers overflowed since their last reset (MuJoCo Warp drops what does
        not fit; solver iteration limits are not counted, as the C engine does not count them)."""
        flags = self.data.overflow.numpy()
        ignored = int(self._mjw.OverflowType.ITERATIONS | self._mjw.OverflowType.LS_ITERATIONS)
        return int(np.count_nonzero(flags & ~ignored))
