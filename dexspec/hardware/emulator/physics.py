"""The physical robot behind the emulated bus: what the servos' encoders would read, given the goals they got.

Two models with one interface (`PlantModel`):

- `MujocoPlant`: the simulation compiler's model of the same spec (`dexspec.compile.model.build_model`), stepped by
  the emulator in real time (or lock-step), so a policy trained "on hardware" meets the same contact physics as
  in simulation. The object servo drives the object's hinge back to a goal angle while its torque is on and leaves
  it free (zero force) while off, as on the real station.
- `FirstOrderPlant`: each servo tracks its goal with a first-order lag and a speed limit; the object only moves
  when its own servo drives it. For protocol/safety tests where contact physics does not matter, and as the
  fallback when MuJoCo or the compiler is not available.

Angles here are joint radians; the emulator converts to servo ticks with the spec's calibration.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from dexspec.schema import Spec


class PlantModel(Protocol):
    n_joints: int

    def advance(self, dt: float, goals: np.ndarray, torque: np.ndarray, obj_goal: float, obj_torque: bool) -> None:
        """Integrate ``dt`` seconds with the current servo goals (rad) and torque-enable flags."""
        ...

    def joint_positions(self) -> np.ndarray: ...

    def joint_velocities(self) -> np.ndarray: ...

    def joint_efforts(self) -> np.ndarray:
        """Actuator effort as a fraction of its limit, signed (drives the emulated Present Current)."""
        ...

    def object_angle(self) -> float: ...

    def set_joint_positions(self, q: np.ndarray) -> None:
        """Move joints kinematically (a person's hand during kinesthetic demos, or a test)."""
        ...

    def set_object_angle(self, angle: float) -> None: ...


class FirstOrderPlant:
    """Servo = first-order lag towards its goal with a speed cap; no contact."""

    def __init__(self, q0: np.ndarray, tau: float = 0.05, max_speed: float = 6.0, object_speed: float = 3.0):
        self.n_joints = len(q0)
        self.q = np.array(q0, dtype=float)
        self.qd = np.zeros(self.n_joints)
        self.tau = tau
        self.max_speed = max_speed
        self.obj = 0.0
        self.object_speed = object_speed
        self._effort = np.zeros(self.n_joints)

    def advance(self, dt: float, goals: np.ndarray, torque: np.ndarray, obj_goal: float, obj_torque: bool) -> None:
        if dt <= 0:
            return
        err = np.where(torque, goals - self.q, 0.0)
        speed = np.clip(err / self.tau, -self.max_speed, self.max_speed)
        step = np.clip(speed * dt, -np.abs(err), np.abs(err))
        self.q += step
        self.qd = step / dt
        self._effort = np.clip(err / 1.5, -0.5, 0.5)  # a lagging servo draws current, never stall current
        if obj_torque:
            d = obj_goal - self.obj
            self.obj += float(np.clip(d, -self.object_speed * dt, self.object_speed * dt))

    def joint_positions(self) -> np.ndarray:
        return self.q.copy()

    def joint_velocities(self) -> np.ndarray:
        return self.qd.copy()

    def joint_efforts(self) -> np.ndarray:
        return self._effort.copy()

    def object_angle(self) -> float:
        return self.obj

    def set_joint_positions(self, q: np.ndarray) -> None:
        self.q = np.array(q, dtype=float)

    def set_object_angle(self, angle: float) -> None:
        self.obj = float(angle)


OBJECT_SERVO_SPEED = 3.0  # rad/s the object station servo turns the object at during a reset


class MujocoPlant:
    """The compiled MuJoCo model of the spec, driven through its position actuators."""

    def __init__(self, spec: Spec, q0: np.ndarray):
        # lazy: MuJoCo and the compiler load only for this plant, so the first-order plant runs without them
        import mujoco

        from dexspec.compile.model import build, compile_model, joint_dof_index, joint_qpos_index
        from dexspec.core.actions import configure_actuators

        self._mj = mujoco
        info = build(spec)
        self.model = m = compile_model(info)
        self.data = mujoco.MjData(m)
        parts = info.robot
        self.n_joints = len(info.joint_names)
        self._act = np.array([m.actuator(a).id for a in info.actuator_names], dtype=int)
        # the servos run their own position PD whatever the spec's action mode is (the task maps actions to goals)
        configure_actuators(m, self._act, "position", parts.ctrl_range, parts.kp, parts.kd, parts.max_torque)
        m.actuator_ctrlrange[self._act] = np.array([[-np.pi, np.pi]] * self.n_joints)
        self._qadr = joint_qpos_index(m, info.joint_names)
        self._dadr = joint_dof_index(m, info.joint_names)
        self._obj_q = int(joint_qpos_index(m, (info.object_joint,))[0])
        self._obj_d = int(joint_dof_index(m, (info.object_joint,))[0])
        self._force_limit = np.asarray(parts.max_torque, dtype=float)
        self.data.qpos[self._qadr] = q0
        self.data.ctrl[self._act] = q0
        mujoco.mj_forward(m, self.data)
        self._frac = 0.0

    def advance(self, dt: float, goals: np.ndarray, torque: np.ndarray, obj_goal: float, obj_torque: bool) -> None:
        m, d = self.model, self.data
        # a torque-off servo is back-drivable: command its present angle so the PD exerts (almost) no force
        q = d.qpos[self._qadr]
        d.ctrl[self._act] = np.where(torque, goals, q)
        self._frac += dt
        n = int(self._frac / m.opt.timestep)
        self._frac -= n * m.opt.timestep
        dt = m.opt.timestep
        for _ in range(min(n, 5000)):
            if obj_torque:
                # the station servo out-muscles the valve: drive the hinge along a speed-limited profile (a force
                # law would need per-object tuning to stay stable on a light valve)
                err = obj_goal - d.qpos[self._obj_q]
                move = float(np.clip(err, -OBJECT_SERVO_SPEED * dt, OBJECT_SERVO_SPEED * dt))
                d.qpos[self._obj_q] += move
                d.qvel[self._obj_d] = move / dt
            self._mj.mj_step(m, d)
            if obj_torque:
                d.qvel[self._obj_d] = 0.0

    def joint_positions(self) -> np.ndarray:
        return self.data.qpos[self._qadr].copy()

    def joint_velocities(self) -> np.ndarray:
        return self.data.qvel[self._dadr].copy()

    def joint_efforts(self) -> np.ndarray:
        return np.clip(self.data.actuator_force[self._act] / self._force_limit, -1.0, 1.0)

    def object_angle(self) -> float:
        return float(self.data.qpos[self._obj_q])

    def set_joint_positions(self, q: np.ndarray) -> None:
        self.data.qpos[self._qadr] = q
        self.data.qvel[self._dadr] = 0.0
        self._mj.mj_forward(self.model, self.data)

    def set_object_angle(self, angle: float) -> None:
        self.data.qpos[self._obj_q] = angle
        self.data.qvel[self._obj_d] = 0.0
        self._mj.mj_forward(self.model, self.data)


def make_plant(spec: Spec, q0: np.ndarray, kind: str = "auto") -> PlantModel:
    """``kind``: "mujoco" (and "auto"): the spec's MuJoCo model; "first_order": a first-order servo response."""
    if kind == "first_order":
        return FirstOrderPlant(q0)
    return MujocoPlant(spec, q0)
