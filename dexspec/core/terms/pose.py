"""The pose of a free object: position and orientation quaternion, and its rotation angle to a goal orientation.

A free state joint's qpos is ``(x, y, z, qw, qx, qy, qz)`` in the station (world) frame, MuJoCo's order. The
observed quaternion is put on the ``qw >= 0`` half of the sphere: ``q`` and ``-q`` are the same orientation, and a
learner should not see a jump of the observation when the simulator's sign flips (the form in-hand reorientation
work observes, with the angle to the goal beside it).
"""

from __future__ import annotations

import numpy as np

POSE_SIZE = 7  # x y z qw qx qy qz


def normalized(quat: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions (a zero quaternion becomes the identity)."""
    q = np.asarray(quat, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    identity = np.zeros_like(q)
    identity[..., 0] = 1.0
    return np.where(n > 0, q / np.where(n > 0, n, 1.0), identity)


def canonical(quat: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions with ``qw >= 0``: one of the two quaternions of each orientation."""
    q = normalized(quat)
    return np.where(q[..., :1] < 0, -q, q)


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product ``a * b`` of (..., 4) quaternions (w, x, y, z): rotate by ``b``, then by ``a``."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def about_z(angle: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions of rotations by ``angle`` (N,) radians about the world's vertical axis."""
    half = 0.5 * np.asarray(angle, dtype=float)
    zero = np.zeros_like(half)
    return np.stack([np.cos(half), zero, zero, np.sin(half)], axis=-1)


def rotation_angle(quat: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """(N,) angle in [0, pi] of the rotation that takes orientation ``goal`` (4,) to each of ``quat`` (N, 4).

    ``2 atan2(|v|, |w|)`` of the relative quaternion ``goal^-1 * q``: exact near 0 and near pi, where ``2 acos(w)``
    loses its digits, and the same for ``q`` and ``-q``."""
    g = normalized(goal)
    conj = g * np.array([1.0, -1.0, -1.0, -1.0])
    rel = multiply(np.broadcast_to(conj, np.shape(quat)), normalized(quat))
    return 2.0 * np.arctan2(np.linalg.norm(rel[..., 1:], axis=-1), np.abs(rel[..., 0]))


def start_poses(pose0: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(N, 7) start poses: ``pose0`` (7,) turned by ``yaw`` (N,) radians about the vertical through its position."""
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    out = np.repeat(np.asarray(pose0, dtype=float)[None, :], yaw.size, axis=0)
    out[:, 3:] = multiply(about_z(yaw), normalized(out[:, 3:]))
    return out
