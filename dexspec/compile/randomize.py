"""Per-environment physics randomization from ``spec.randomization``, through ``mujoco.batch.Batch.expand``.

Multipliers are drawn per environment per reset, uniformly in the spec's ranges, and applied to the compiled
model's nominal values, so the MJCF is never recompiled: kp and kd scale the PD gains of the robot's actuators,
friction the sliding friction of every geom, damping the damping of every joint, max_torque the robot actuators'
force limit (a weaker or stronger servo; in torque modes the motor's whole torque-speed line, torque per unit
action and back-EMF damping too, so its no-load speed stays). A range ``[x, x]`` is the fixed plant ``x`` exactly.
Quantities are drawn in that order, so adding one to a spec leaves the draws of the others as they were.
"""

from __future__ import annotations

import numpy as np


class Randomizer:
    def __init__(self, spec, model, batch, act_ids: np.ndarray, pd_mode: bool):
        r = spec.randomization
        names = ("kp", "kd", "friction", "damping", "max_torque")
        self.ranges = {k: getattr(r, k) for k in names if getattr(r, k) is not None}
        if not pd_mode:  # torque modes have no PD gains to randomize
            self.ranges.pop("kp", None)
            self.ranges.pop("kd", None)
        self.batch, self.act_ids, self.pd_mode = batch, act_ids, pd_mode
        self.nominal = {
            "gainprm": model.actuator_gainprm.copy(),
            "biasprm": model.actuator_biasprm.copy(),
            "friction": model.geom_friction.copy(),
            "damping": model.dof_damping.copy(),
            "forcerange": model.actuator_forcerange.copy(),
        }
        self.views: dict[str, np.ndarray] = {}
        motor = "max_torque" in self.ranges and not pd_mode  # the torque modes' gain and back-EMF scale too
        if "kp" in self.ranges or "kd" in self.ranges or motor:
            self.views["gainprm"] = batch.expand("actuator_gainprm")
            self.views["biasprm"] = batch.expand("actuator_biasprm")
        if "friction" in self.ranges:
            self.views["friction"] = batch.expand("geom_friction")
        if "damping" in self.ranges:
            self.views["damping"] = batch.expand("dof_damping")
        if "max_torque" in self.ranges:
            self.views["forcerange"] = batch.expand("actuator_forcerange")
        self.last: dict[str, np.ndarray] = {}

    @property
    def active(self) -> bool:
        return bool(self.ranges)

    def apply(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """Draw and write new multipliers; returns them, (N,) per randomized quantity."""
        n = self.batch.nsim
        m = {k: rng.uniform(v.low, v.high, size=n) for k, v in self.ranges.items()}
        ids = self.act_ids
        if "gainprm" in self.views and self.pd_mode:
            kp = m.get("kp", np.ones(n))[:, None]
            kd = m.get("kd", np.ones(n))[:, None]
            gain, bias = self.views["gainprm"], self.views["biasprm"]
            gain[:, ids, 0] = self.nominal["gainprm"][ids, 0] * kp
            bias[:, ids, 1] = self.nominal["biasprm"][ids, 1] * kp
            bias[:, ids, 2] = self.nominal["biasprm"][ids, 2] * kd
        if "friction" in self.views:
            self.views["friction"][:, :, 0] = self.nominal["friction"][None, :, 0] * m["friction"][:, None]
        if "damping" in self.views:
            self.views["damping"][:] = self.nominal["damping"][None, :] * m["damping"][:, None]
        if "forcerange" in self.views:
            scale = m["max_torque"][:, None]
            self.views["forcerange"][:, ids, :] = self.nominal["forcerange"][ids, :] * scale[:, :, None]
            if not self.pd_mode:
                self.views["gainprm"][:, ids, 0] = self.nominal["gainprm"][ids, 0] * scale
                self.views["biasprm"][:, ids, 2] = self.nominal["biasprm"][ids, 2] * scale
        self.last = m
        return m
