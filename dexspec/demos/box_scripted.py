"""Scripted box roll for the D'Claw: finger 0 presses the box's faces round its hinge, one face a stroke.

``dexspec.demos.scripted.CONTROLLERS`` names ``BoxPush`` by module path (imported on first use).

Geometry (``dexspec.compile.assets.objects.box``): the box rolls about the x axis; finger 0 sits at azimuth 0 on
the box's long axis, so its base joint swings the tip across the box (y) and its mid and tip joints move it radially
(x) and up. Within ROBEL's joint ranges the tip gets no higher than about 8.5 cm above the floor over the box (9.3 cm at
the box's end), lower than a corner's highest point plus the tip radius: it cannot pass over the box. So the return
stroke goes round the box's end: the tip retracts radially past it (x 0.10, the end is at 0.08), crosses over in y
out there where nothing is in its way, and comes back in over the next face.

The push is a press: the tip presses on a face just behind the face's leading corner (leading in the rolling
direction), where the lever about the hinge is longest, and is commanded to where that point would be with the box
rolled a little further, so it follows the face as the box turns. Pressing at the corner itself would let the tip
slip round it or slide back along the face to the face's centre, where a press has no lever.
"""

from __future__ import annotations

import math

import numpy as np

from dexspec.compile.assets.objects import box
from dexspec.compile.assets.robots import dclaw
from dexspec.demos.scripted import _PositionController, object_angle_from, tip_positions


def _rotate(points: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Points (..., 2) in the (y, z-above-hinge) plane turned by ``angle`` (broadcast) in the rolling direction."""
    c, s = np.cos(angle), np.sin(angle)
    y, h = points[..., 0], points[..., 1]
    return np.stack([y * c - h * s, y * s + h * c], axis=-1)


class BoxPush(_PositionController):
    """Finger 0 rolls the box; fingers 1 and 2 stay tucked up, clear of the corners' sweep.

    A stroke: come in at ``X0`` over the face to press, press it round in the rolling direction until the pressed
    point is as low as the tip reaches, retract radially to ``X_OUT`` past the box's end, cross over in y out there
    to above the next face, go in again. Every decision is taken from the observation alone, with no clock and no
    memory: where the tip really is (forward kinematics of the measured joint angles) picks the stage (inside the
    box's length: press on the face under the tip; outside: cross over; the tip's own x keeps it in its stage, no
    flag), the box angle picks the face and the direction, so a perturbed tip or box simply re-enters the right
    stage, and the closed loop rolls the box back when it overshoots. That makes demos that survive execution noise
    and that a memoryless policy can clone (the demo labels are a function of the observation). The joints are
    commanded at most ``LEAD`` ahead of where they are, along the straight line to their target, so the servos,
    ramping at the joint speed limit, follow the tip's path instead of cutting a corner through the box.
    """

    BACK = 0.006  # m: the tip presses this far behind the face's leading corner (along the face)
    HOVER_BACK = 0.01  # m: ... and comes in this far behind it
    GLIDE = (0.025, 0.035)  # m: a tip further than GLIDE[0] behind the corner glides (fully from GLIDE[1]), no press
    PRESS = 0.003  # m: ... and is commanded this far into the face
    GAP = 0.006  # m: a tip coming in hovers this far above the face
    ADVANCE = math.radians(40)  # a pressing tip is commanded where its point is with the box rolled this much further
    # (no further than the goal)
    LOW = 0.048  # m above the floor: a face whose pressed point is this low is finished (the tip reaches ~0.045)
    LOW_BLEND = 0.006  # m: the tip retracts over this last stretch above LOW
    ENTER = 0.06  # m: the next face is the one furthest behind whose pressed point is at least this high
    X0 = 0.065  # m: finger 0's tip plane along the box (its end is at 0.08), just outside the finger's mount
    X_OUT = 0.10  # m: the tip plane for crossing over, past the box's end + tip radius (0.091)
    INSIDE, OUTSIDE = 0.085, 0.094  # m: a tip at x < INSIDE presses, at x > OUTSIDE crosses over (blended between)
    IN = (0.072, 0.078)  # m: a tip coming in hovers until x < IN[1], pressing fully from IN[0]
    NEAR = (0.015, 0.035)  # m: a crossing tip goes in as it comes this close to the hover point (fully at NEAR[0])
    LIFT = 0.056  # m above the floor: a retracting tip rises to at least this (lower, x 0.10 is out of reach)
    LEAD = 0.4  # rad: the joints are commanded at most this far ahead of where they are (the servos lag ~0.2)
    DONE = math.radians(10)  # this close to the goal the tip retracts and waits outside
    PARK = (0.0, 0.07)  # y, z (m) of the waiting tip at X_OUT
    TUCK = (0.10, 0.085)  # radius, height (m) of fingers 1 and 2: outside the box's width, over its sweep

    def __init__(self, spec):
        super().__init__(spec)
        hy, hz = box.HALF_SIZE[1], box.HALF_SIZE[2]
        # Per face, in the box's frame at angle 0 (y, z above the hinge; y mirrored for a negative roll), in the
        # rolling order top, -y side, bottom, +y side: its leading corner, outward normal, distance from the hinge
        # and the direction along it towards the leading corner.
        self.corner = np.array([(-hy, hz), (-hy, -hz), (hy, -hz), (hy, hz)])
        self.normal = np.array([(0.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, 0.0)])
        self.dist = np.array([hz, hy, hz, hy])
        self.along = np.array([(-1.0, 0.0), (0.0, -1.0), (1.0, 0.0), (0.0, 1.0)])
        self.corner_angle = np.arctan2(-self.corner[:, 0], self.corner[:, 1])  # round the hinge from the top

    def _face_point(self, back: float, offset: float) -> np.ndarray:
        """(4, 2) per face, box frame: ``back`` behind the leading corner, ``offset`` out from the face."""
        return self.corner - back * self.along + offset * self.normal

    def _goal(self, x: np.ndarray, yz: np.ndarray, phi: np.ndarray, remaining: np.ndarray) -> np.ndarray:
        """(N, 3) where finger 0's tip heads now (x, mirrored y, z), from where it is, the box angle ``phi`` and
        the roll ``remaining`` to the goal (both mirrored: the rolling direction is positive)."""
        done = remaining < self.DONE
        n = x.shape[0]
        rows = np.arange(n)
        p = yz - np.array([0.0, box.AXIS_HEIGHT])
        # the face under the tip: the one it is furthest outside of
        in_box = _rotate(p, -phi)
        separation = in_box @ self.normal.T - self.dist[None, :]
        face = np.argmax(separation, axis=1)
        behind = np.einsum("nk,nk->n", self.corner[face] - in_box, self.along[face])  # tip behind its face's corner
        pressed = _rotate(self._face_point(self.BACK, dclaw.TIP_RADIUS - self.PRESS)[None], phi[:, None])  # (N,4,2)
        pressed_z = pressed[..., 1] + box.AXIS_HEIGHT
        # the next face to press: the one furthest behind (its leading corner least far round) still high enough
        rel_all = (self.corner_angle[None, :] + phi[:, None] + np.pi) % (2 * np.pi) - np.pi
        rel = np.where(pressed_z >= self.ENTER, rel_all, np.inf)
        nxt = np.where(np.isfinite(rel).any(axis=1), np.argmin(rel, axis=1), np.argmax(pressed_z, axis=1))
        hovers = self._face_point(self.HOVER_BACK, dclaw.TIP_RADIUS + self.GAP)
        hover = _rotate(hovers[nxt], phi) + np.array([0.0, box.AXIS_HEIGHT])
        near = np.clip((self.NEAR[1] - np.linalg.norm(yz - hover, axis=1)) / (self.NEAR[1] - self.NEAR[0]), 0.0, 1.0)
        near[done] = 0.0
        out = np.clip((x - self.INSIDE) / (self.OUTSIDE - self.INSIDE), 0.0, 1.0)  # 0 pressing .. 1 crossing over

        # inside the box's length: press the face under the tip round (hovering until the tip is fully in, gliding
        # over the face to its leading corner first: a press far behind it has no lever, or rolls the box back),
        # retracting radially once the pressed point is as low as the tip reaches, and when done
        glide = np.clip((behind - self.GLIDE[0]) / (self.GLIDE[1] - self.GLIDE[0]), 0.0, 1.0)
        hold = np.maximum(glide, near * np.clip((x - self.IN[0]) / (self.IN[1] - self.IN[0]), 0.0, 1.0))[:, None]
        ahead = phi + np.minimum(self.ADVANCE, remaining)
        press = _rotate(self._face_point(self.BACK, dclaw.TIP_RADIUS - self.PRESS)[face], ahead)
        press = press + np.array([0.0, box.AXIS_HEIGHT])
        over = _rotate(hovers[face], phi) + np.array([0.0, box.AXIS_HEIGHT])
        retract = np.clip((self.LOW + self.LOW_BLEND - pressed_z[rows, face]) / self.LOW_BLEND, 0.0, 1.0)
        retract[done] = 1.0
        lifted = np.stack([yz[:, 0], np.maximum(yz[:, 1], self.LIFT)], axis=1)
        inside_yz = (1 - retract[:, None]) * ((1 - hold) * press + hold * over) + retract[:, None] * lifted
        inside_x = self.X0 + retract * (self.X_OUT - self.X0)
        # outside: cross over to the next hover point (to the parking point when done), go in once close to it
        outside_yz = np.where(done[:, None], np.array(self.PARK)[None, :], hover)
        outside_x = self.X_OUT + near * (self.X0 - self.X_OUT)
        goal_yz = (1 - out[:, None]) * inside_yz + out[:, None] * outside_yz
        return np.stack([(1 - out) * inside_x + out * outside_x, goal_yz[:, 0], goal_yz[:, 1]], axis=1)

    def act(self, observation: np.ndarray, t: int) -> np.ndarray:
        """Normalized joint targets (N, 9) from the observation alone (``t`` is unused: there is no clock)."""
        n = observation.shape[0]
        theta = object_angle_from(observation, self.spec, self.slices)
        error = self.spec.goal.angle - theta
        sign = np.where(error >= 0, 1.0, -1.0)  # roll towards the goal from either side; mirror y for a negative roll
        q = observation[:, self.slices["joint_angles"]]
        tip = tip_positions(q)[:, 0]
        yz = np.stack([sign * tip[:, 1], tip[:, 2]], axis=1)
        goal = self._goal(tip[:, 0], yz, sign * theta, np.abs(error))
        x0, y0, z0 = goal[:, 0], sign * goal[:, 1], goal[:, 2]
        az = np.stack(
            [np.arctan2(y0, x0), np.full(n, dclaw.finger_azimuth(1)), np.full(n, dclaw.finger_azimuth(2))], axis=1
        )
        radius = np.stack([np.hypot(x0, y0), np.full(n, self.TUCK[0]), np.full(n, self.TUCK[0])], axis=1)
        height = np.stack([z0, np.full(n, self.TUCK[1]), np.full(n, self.TUCK[1])], axis=1)
        target = np.clip(dclaw.inverse_kinematics(az, radius, height), self.low, self.high)
        # along the straight joint-space line to the target, at most LEAD ahead: the servos follow the tip's path
        gap = target - q
        lead = np.minimum(1.0, self.LEAD / np.maximum(np.abs(gap).max(axis=1, keepdims=True), 1e-9))
        return self.normalize(q + lead * gap)
