"""Scripted controllers: slow, suboptimal, but successful, like kinesthetic demonstrations.

They read only the ``VectorTask`` observation (so they can drive the hardware task too) and return normalized
position actions; ``make_scripted_controller(spec)`` picks one by object type through ``CONTROLLERS`` (the door's
controller is named there by module path and imported on first use). ``dexspec demos generate`` reuses them.

The D'Claw valve gait: every finger repeats lift -> move behind the next spoke -> lower -> push it counter-clockwise
along a circle around the hinge, using the claw's analytic inverse kinematics; it holds the fingers up once the
valve is within a few degrees of the goal. The box push: finger 0 goes down behind a corner and drags it round
the hinge, lifts, and repeats; each stage is chosen from where the tip and the box are, not from the time.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np

from dexspec.compile.assets.robots import dclaw
from dexspec.schema.catalog import term_size
from dexspec.schema.sizes import action_size, observed_terms

if TYPE_CHECKING:
    from dexspec.schema import Spec


def observation_slices(spec) -> dict[str, slice]:
    """Where each observation term sits in the observation vector of the spec's task.

    Sizes come from the term catalogue, the one declaration the task's layout is checked against, so a new term
    cannot shift the slices of the terms after it.
    """
    out, k = {}, 0
    for name in observed_terms(spec):
        size = term_size(name, action_size(spec))
        out[name] = slice(k, k + size)
        k += size
    return out


def object_angle_from(obs: np.ndarray, spec, slices: dict[str, slice]) -> np.ndarray:
    """The object angle from whichever object term the observation has (angle, goal distance or sin/cos)."""
    if "object_angle" in slices:
        return obs[:, slices["object_angle"]][:, 0]
    if "goal_distance" in slices:
        return obs[:, slices["goal_distance"]][:, 0] + spec.goal.angle
    if "object_angle_sincos" in slices:
        sc = obs[:, slices["object_angle_sincos"]]
        return np.arctan2(sc[:, 0], sc[:, 1])
    raise ValueError(f"spec '{spec.name}': a scripted controller needs an object term in the observation")


def tip_positions(q: np.ndarray) -> np.ndarray:
    """Forward kinematics of the D'Claw: fingertip centres (N, 3 fingers, xyz), world frame, from joint angles (N, 9).

    The inverse of ``dclaw.inverse_kinematics``; it lets a controller decide from where its fingers really are."""
    q = q.reshape(q.shape[0], 3, 3)
    q0, q1, q2 = q[..., 0], q[..., 1], q[..., 2]
    u = -dclaw.LINK2 * np.sin(q1) - dclaw.LINK3 * np.sin(q1 + q2)  # radial, from the mount
    v = -dclaw.LINK2 * np.cos(q1) - dclaw.LINK3 * np.cos(q1 + q2)  # along the hanging link, from the mid axis
    d = dclaw.LINK1 - v
    tangential, down = d * np.sin(q0), -d * np.cos(q0)
    phi = np.array([dclaw.finger_azimuth(i) for i in range(3)])
    r = dclaw.MOUNT_RADIUS + u
    x = r * np.cos(phi) - tangential * np.sin(phi)
    y = r * np.sin(phi) + tangential * np.cos(phi)
    return np.stack([x, y, dclaw.base_height() + down], axis=-1)


def require_position_mode(spec) -> None:
    """Scripted controllers output joint-position targets; any other action mode would misread them."""
    if spec.action.mode != "position":
        raise ValueError(
            f"spec '{spec.name}': scripted controllers command joint positions; action.mode is "
            f"'{spec.action.mode}' (use action=position for demos)"
        )


class _PositionController:
    """Shared plumbing: joint targets (radians) -> normalized position actions."""

    def __init__(self, spec):
        if spec.robot.type != "dclaw":
            raise ValueError(
                f"spec '{spec.name}': the scripted {spec.object.type} controller drives the D'Claw, "
                f"not '{spec.robot.type}'"
            )
        require_position_mode(spec)
        parts = dclaw.build(spec)
        self.spec, self.low, self.high = spec, parts.ctrl_range[:, 0], parts.ctrl_range[:, 1]
        self.slices = observation_slices(spec)
        self.action_size = len(parts.joint_names)
        self.rng = np.random.default_rng(0)

    def normalize(self, q: np.ndarray) -> np.ndarray:
        return np.clip(2.0 * (q - self.low) / (self.high - self.low) - 1.0, -1.0, 1.0)

    def reset(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)


class ValveGait(_PositionController):
    """Finger gait for the D'Claw valve (any spoke count).

    Two stages repeat: return (lift, move over to behind the next spoke, lower) and push (along the contact circle).
    Each stage follows its tip path at the claw's joint speed limit (the servos' profile velocity): the path is
    sampled, every piece gets the time its fastest-moving joint needs, and the stage lasts that long plus one control
    step to settle. The gait is as fast as the real claw can follow, never faster, and no joint lags its path (a
    lagging fold joint would swing a low tip back into a spoke).
    """

    RADIUS = 0.07  # m, contact circle around the hinge
    LOW, HIGH = 0.045, 0.076  # m, tip height pushing / moving over the spokes (top 6 cm + tip radius 1.1 cm + 5 mm)
    BEHIND = math.radians(22)  # how far behind (clockwise of) a spoke a tip is lowered
    REACH = math.radians(92)  # the tips move within +-REACH of their finger's azimuth
    CONTACT = math.radians(15)  # tip + spoke half-widths, as an angle on the contact circle
    DONE = math.radians(4)  # stop pushing this close to the goal
    SETTLE = 1  # control steps a stage waits after the set points have arrived
    SAMPLES = 12  # path samples per piece of a stage

    def __init__(self, spec):
        super().__init__(spec)
        from dexspec.compile.assets.objects.valve import spoke_offset
        from dexspec.schema.catalog import DCLAW_SERVO

        # an MJCF valve (``--controller valve``) declares no spoke count: ROBEL's valve3, three spokes, mounted as the
        # built-in valve (spoke 0 between fingers 0 and 1)
        self.n_spokes = getattr(spec.object, "spokes", 3)
        self.offset = spoke_offset(self.n_spokes)
        self.max_step = DCLAW_SERVO.max_velocity / spec.robot.control_rate  # rad a joint moves in a control step
        self._n = -1

    def reset(self, seed: int) -> None:
        super().reset(seed)
        self._n = -1

    def _spoke_to_push(self, theta: float) -> float:
        """Relative azimuth (to each finger, the same for all by symmetry) of the spoke to push next."""
        k = np.arange(self.n_spokes)
        rel = (self.offset + theta + 2 * np.pi * k / self.n_spokes + np.pi) % (2 * np.pi) - np.pi
        rel = rel[rel >= -self.REACH + self.BEHIND]
        return float(rel.min()) if rel.size else -self.REACH + self.BEHIND

    def _pose(self, alpha: np.ndarray, height: np.ndarray) -> np.ndarray:
        az = alpha[:, None] + np.array([dclaw.finger_azimuth(i) for i in range(3)])[None, :]
        n = alpha.shape[0]
        q = dclaw.inverse_kinematics(az, np.full((n, 3), self.RADIUS), np.repeat(height[:, None], 3, axis=1))
        return np.clip(q, self.low, self.high)

    def _timed(self, corners: list[tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
        """A polyline in (azimuth, height) through ``corners``: its samples (K, 2) and the control step each is
        reached at when the fastest joint of every piece moves at the speed limit (K,)."""
        f = np.linspace(0.0, 1.0, self.SAMPLES + 1)[1:, None]
        points = [np.array(corners[0])[None]]
        for a, b in zip(corners[:-1], corners[1:], strict=True):
            points.append(np.array(a) + (np.array(b) - np.array(a)) * f)
        path = np.concatenate(points)
        q = self._pose(path[:, 0], path[:, 1])
        dt = np.abs(np.diff(q, axis=0)).max(axis=1) / self.max_step
        return path, np.concatenate([[0.0], np.cumsum(dt)])

    def _plan(self, i: int, theta: float) -> None:
        stage = (self.stage[i] + 1) % 2
        self.stage[i] = stage
        alpha, height = self.tip[i]
        if stage == 0:  # lift where the push ended, move over to behind the next spoke (passed at the end), lower
            start = self._spoke_to_push(theta) - self.BEHIND
            remaining = max(self.spec.goal.angle - theta, 0.0)
            self.end[i] = min(self.REACH, start + self.BEHIND - self.CONTACT + remaining)
            corners = [(alpha, height), (alpha, self.HIGH), (start, self.HIGH), (start, self.LOW)]
        else:  # push the spoke round to the end of the push
            corners = [(alpha, height), (self.end[i], self.LOW)]
        self.path[i], self.clock[i] = self._timed(corners)
        self.elapsed[i] = 0
        self.left[i] = int(math.ceil(self.clock[i][-1] - 1e-9)) + self.SETTLE

    def act(self, observation: np.ndarray, t: int) -> np.ndarray:
        n = observation.shape[0]
        theta = object_angle_from(observation, self.spec, self.slices)
        if self._n != n:  # a new batch: every finger starts by lifting where it is (the reset pose: above alpha 0)
            self._n = n
            self.stage = np.full(n, -1)
            self.left = np.zeros(n, dtype=int)
            self.elapsed = np.zeros(n, dtype=int)
            self.tip = np.tile(np.array([0.0, self.HIGH]), (n, 1))  # (azimuth, height) where the stage ends
            self.end = np.zeros(n)
            self.path: list[np.ndarray] = [np.zeros((1, 2))] * n
            self.clock: list[np.ndarray] = [np.zeros(1)] * n
        alpha, height = np.zeros(n), np.zeros(n)
        for i in range(n):
            if self.left[i] <= 0:  # the fingers have arrived: plan the next stage
                self._plan(i, float(theta[i]))
            self.elapsed[i] += 1
            clock, path = self.clock[i], self.path[i]
            alpha[i] = np.interp(self.elapsed[i], clock, path[:, 0])
            height[i] = np.interp(self.elapsed[i], clock, path[:, 1])
            self.tip[i] = path[-1]
            self.left[i] -= 1
        done = theta > self.spec.goal.angle - self.DONE
        height[done] = self.HIGH
        return self.normalize(self._pose(alpha, height))


class ScriptedController(Protocol):
    """What demo generation and renders drive: a fresh episode's seed, then one batched action per step."""

    def reset(self, seed: int) -> None: ...

    def act(self, observation: np.ndarray, t: int) -> np.ndarray: ...


# object type -> controller class, or "module:Class" imported on first use (the box's and the door's live in their
# own modules).
CONTROLLERS: dict[str, Callable[[Spec], ScriptedController] | str] = {
    "valve": ValveGait,
    "box": "dexspec.demos.box_scripted:BoxPush",
    "door": "dexspec.demos.door_scripted:DoorPull",
}


def make_scripted_controller(spec: Spec, name: str | None = None) -> ScriptedController:
    """A controller with ``reset(seed)`` and ``act(observation (N, obs), t) -> (N, act)`` for the spec's task.

    ``name`` (a ``CONTROLLERS`` key) picks one by name instead of by object type: an MJCF object that is a valve
    (``object: {type: mjcf, ...}``) can use the valve gait."""
    key = spec.object.type if name is None else name
    if key not in CONTROLLERS:
        if name is not None:
            raise ValueError(f"--controller {name}: no such scripted controller (known: {', '.join(CONTROLLERS)})")
        raise ValueError(f"no scripted controller for object '{key}' (known: {', '.join(CONTROLLERS)})")
    entry = CONTROLLERS[key]
    if isinstance(entry, str):
        import importlib

        module_name, _, attr = entry.partition(":")
        try:
            entry = getattr(importlib.import_module(module_name), attr)
        except ModuleNotFoundError as err:
            if err.name != module_name:
                raise
            raise ValueError(f"the scripted controller for '{key}' is not implemented yet ({entry})") from err
    return entry(spec)
