"""Action modes: how a normalized action in [-1, 1] becomes actuator controls, vectorized over N environments.

All modes drive one set of general actuators; ``configure_actuators`` writes their gains for the mode into the
compiled model once (PD servos for position/velocity/acceleration, pure motors for torque/torque_rate), so switching
mode never changes the MJCF structure.

- position: the action maps linearly onto the commanded range; the PD tracks it.
- velocity: ``target += a * scale * max_velocity * dt`` each control step (clipped to the range).
- acceleration: ``v += a * scale * max_velocity / ACCEL_TIME * dt; target += v * dt`` (v clipped to max velocity,
  zeroed where the target hits a limit).
- torque: ``tau = a * max_torque``.
- torque_rate: ``tau += a * scale * max_torque / TORQUE_RISE_TIME * dt`` (clipped to the force limit).

In the PD modes the result is the servo's goal; a servo with a Profile Velocity (the D'Claw's Dynamixels) does not
jump to it but moves its set point towards it at that speed. `ProfileVelocity` is that trajectory generator for a
simulation, one set point per physics step; on hardware the servo's firmware runs it. Torque modes have no set point:
there the motor's torque-speed line limits the joint speed (``configure_actuators``' ``no_load_speed``: back-EMF
damping ``max_torque / no_load_speed``, so a full +-1 action drives a free joint at most at the no-load speed).
"""

from __future__ import annotations

import numpy as np

ACCEL_TIME = 0.25  # s: a unit acceleration action reaches max velocity in this time
TORQUE_RISE_TIME = 0.25  # s: a unit torque-rate action reaches the force limit in this time
PD_MODES = ("position", "velocity", "acceleration")


def configure_actuators(
    model,
    act_ids: np.ndarray,
    mode: str,
    ctrl_range: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    max_torque: np.ndarray,
    no_load_speed: np.ndarray | None = None,
) -> None:
    """Write the mode's actuator gains and control ranges into the compiled model.

    ``no_load_speed`` (rad/s per joint, None or inf: no back-EMF) gives torque modes the motor's torque-speed line.
    """
    model.actuator_gainprm[act_ids, :] = 0.0
    model.actuator_biasprm[act_ids, :] = 0.0
    model.actuator_ctrllimited[act_ids] = 1
    model.actuator_forcelimited[act_ids] = 1
    model.actuator_forcerange[act_ids] = np.stack([-max_torque, max_torque], axis=1)
    if mode in PD_MODES:
        model.actuator_gainprm[act_ids, 0] = kp
        model.actuator_biasprm[act_ids, 1] = -kp
        model.actuator_biasprm[act_ids, 2] = -kd
        model.actuator_ctrlrange[act_ids] = ctrl_range
    elif mode in ("torque", "torque_rate"):
        model.actuator_gainprm[act_ids, 0] = 1.0
        model.actuator_ctrlrange[act_ids] = np.stack([-max_torque, max_torque], axis=1)
        if no_load_speed is not None:
            model.actuator_biasprm[act_ids, 2] = -np.asarray(max_torque) / np.asarray(no_load_speed, dtype=float)
    else:
        raise ValueError(f"unknown action mode '{mode}'")


class ActionMapper:
    """Holds the integrator state of derivative modes; ``__call__`` maps (N, n) actions to (N, n) controls."""

    def __init__(
        self,
        mode: str,
        scale: float,
        period: float,
        ctrl_range: np.ndarray,
        max_velocity: np.ndarray,
        max_torque: np.ndarray,
        num_envs: int,
    ):
        self.mode, self.scale, self.dt = mode, scale, period
        self.low, self.high = ctrl_range[:, 0], ctrl_range[:, 1]
        self.max_velocity, self.max_torque = max_velocity, max_torque
        n = len(self.low)
        self.target = np.zeros((num_envs, n))
        self.velocity = np.zeros((num_envs, n))
        self.torque = np.zeros((num_envs, n))

    def reset(self, qpos: np.ndarray) -> np.ndarray:
        """Start all integrators from the reset pose; returns the controls to hold that pose."""
        self.target[:] = np.clip(qpos, self.low, self.high)
        self.velocity[:] = 0.0
        self.torque[:] = 0.0
        return self.torque.copy() if self.mode in ("torque", "torque_rate") else self.target.copy()

    def __call__(self, a: np.ndarray) -> np.ndarray:
        mode = self.mode
        if mode == "position":
            self.target[:] = self.low + (a + 1.0) * 0.5 * (self.high - self.low)
            return self.target
        if mode == "velocity":
            self.target += a * (self.scale * self.dt) * self.max_velocity
            np.clip(self.target, self.low, self.high, out=self.target)
            return self.target
        if mode == "acceleration":
            self.velocity += a * (self.scale * self.dt / ACCEL_TIME) * self.max_velocity
            np.clip(self.velocity, -self.max_velocity, self.max_velocity, out=self.velocity)
            self.target += self.velocity * self.dt
            clipped = np.clip(self.target, self.low, self.high)
            self.velocity[clipped != self.target] = 0.0
            self.target[:] = clipped
            return self.target
        if mode == "torque":
            self.torque[:] = a * self.max_torque
            return self.torque
        if mode == "torque_rate":
            self.torque += a * (self.scale * self.dt / TORQUE_RISE_TIME) * self.max_torque
            np.clip(self.torque, -self.max_torque, self.max_torque, out=self.torque)
            return self.torque
        raise ValueError(f"unknown action mode '{mode}'")


def deadband_goal(goal: np.ndarray, qpos: np.ndarray, band: float) -> np.ndarray:
    """The goal a servo with a deadband of ``band`` rad acts on: the joint angle plus the part of the position error
    beyond the band (an error inside the band is no error at all).

    What it models: a servo that does not correct small position errors (firmware deadband, or the free play of
    backlash seen from the motor's encoder), evaluated once a control step against the last joint reading. A goal
    change smaller than the band does not move the joint; a larger one moves it by the excess; a joint the servo
    holds yields to a load (gravity, contact) until the error exceeds the band. What it does not model: free play
    *between* the motor and the link (the joint stays stiffly coupled to its servo inside the band), hysteresis of
    the friction, or a band that acts faster than the control rate.
    """
    error = goal - qpos
    return qpos + np.sign(error) * np.maximum(np.abs(error) - band, 0.0)


class ProfileVelocity:
    """A servo's trajectory generator (Dynamixel Profile Velocity, Profile Acceleration 0), for N simulations.

    The set point moves from where it is towards the goal at ``max_velocity`` and stops on it; ``substeps`` returns
    the set point of every physics step of a control step at once, so a batched simulator steps them in one call.
    Joints with an infinite ``max_velocity`` jump to the goal, as a plain PD set point does.
    """

    def __init__(self, max_velocity: np.ndarray, timestep: float, num_envs: int):
        self.max_velocity = np.asarray(max_velocity, dtype=float)  # (n,) rad/s
        self.max_step = self.max_velocity * timestep  # (n,) rad per physics step
        self.setpoint = np.zeros((num_envs, len(self.max_step)))
        self.last_substeps = self.setpoint[:, None, :]  # (N, n, joints): the set points of the last control step

    @property
    def active(self) -> bool:
        """Whether any joint has a finite profile velocity (otherwise controls are the goals themselves)."""
        return bool(np.isfinite(self.max_step).any())

    def reset(self, setpoint: np.ndarray) -> None:
        self.setpoint[:] = setpoint

    def anchor(self, goal: np.ndarray, measured: np.ndarray, control_period: float) -> np.ndarray:
        """ROBEL's rule (``robot.goal_anchor: measured``): keep the set point and the goal within one control
        period of motion at ``max_velocity`` from the ``measured`` joint angles (N, joints); returns the goal."""
        window = self.max_velocity * control_period  # inf for joints without a profile: no clipping
        low, high = measured - window, measured + window
        np.clip(self.setpoint, low, high, out=self.setpoint)
        return np.clip(goal, low, high)

    def substeps(self, goal: np.ndarray, n: int) -> np.ndarray:
        """(N, n, joints): the set point before each of the next ``n`` physics steps, heading for ``goal``."""
        k = np.arange(1, n + 1, dtype=float)[None, :, None]
        delta = np.asarray(goal, dtype=float) - self.setpoint
        limit = k * self.max_step
        out = self.setpoint[:, None, :] + np.clip(delta[:, None, :], -limit, limit)
        self.setpoint[:] = out[:, -1]
        self.last_substeps = out
        return out
