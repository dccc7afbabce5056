"""A free object's pose terms: the rotation angle to a goal orientation, the observed quaternion, the start poses."""

from __future__ import annotations

import numpy as np

from dexspec.core.terms import BatchState
from dexspec.core.terms.observation import OBSERVATION_TERMS
from dexspec.core.terms.pose import about_z, rotation_angle, start_poses
from dexspec.core.terms.reward import REWARD_TERMS
from dexspec.core.terms.success import SUCCESS_SIGNALS

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _state(pose: np.ndarray, goal: np.ndarray) -> BatchState:
    n = len(pose)
    return BatchState(
        qpos=np.zeros((n, 1)),
        qvel=np.zeros((n, 1)),
        object_angle=np.zeros(n),
        object_initial=np.zeros(n),
        goal=0.0,
        last_action=np.zeros((n, 1)),
        object_pose=pose,
        goal_orientation=goal,
    )


def test_a_quarter_turn_about_z_is_half_pi() -> None:
    q = about_z(np.array([np.pi / 2]))
    assert np.allclose(q, [[np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]])
    assert np.allclose(rotation_angle(q, IDENTITY), [np.pi / 2])
    assert np.allclose(rotation_angle(IDENTITY[None], q[0]), [np.pi / 2])  # symmetric


def test_the_angle_ignores_the_quaternion_sign_and_reaches_pi() -> None:
    q = about_z(np.array([0.3, np.pi, -2.0]))
    assert np.allclose(rotation_angle(-q, IDENTITY), [0.3, np.pi, 2.0])
    tilt = np.array([[np.cos(0.25), np.sin(0.25), 0.0, 0.0]])  # 0.5 rad about x
    assert np.allclose(rotation_angle(tilt, about_z(np.array([0.5]))[0]), [2 * np.arccos(np.cos(0.25) ** 2)])


def test_the_pose_observation_is_position_then_a_w_positive_quaternion() -> None:
    pose = np.array([[0.1, -0.2, 0.03, -np.cos(0.5), 0.0, 0.0, -np.sin(0.5)]])  # a 1 rad yaw with w < 0
    s = _state(pose, IDENTITY)
    obs = OBSERVATION_TERMS["object_pose"].fn(s)
    assert obs.shape == (1, 7) and OBSERVATION_TERMS["object_pose"].facts.size == 7
    assert np.allclose(obs, [[0.1, -0.2, 0.03, np.cos(0.5), 0.0, 0.0, np.sin(0.5)]])
    assert np.allclose(OBSERVATION_TERMS["object_orientation_error"].fn(s), [[1.0]])


def test_reward_and_success_read_the_angle_to_the_goal() -> None:
    goal = about_z(np.array([np.pi / 2]))[0]
    pose = np.zeros((2, 7))
    pose[:, 3:] = about_z(np.array([0.0, np.pi / 2 - 0.1]))
    s = _state(pose, goal)
    a = np.zeros((2, 1))
    assert np.allclose(REWARD_TERMS["object_orientation_error"](s, a, {}), [np.pi / 2, 0.1])
    assert np.allclose(REWARD_TERMS["object_orientation_within"](s, a, {"threshold": 0.2}), [0.0, 1.0])
    assert np.allclose(SUCCESS_SIGNALS["object_orientation_error"](s), [np.pi / 2, 0.1])


def test_start_poses_turn_the_model_pose_about_the_vertical() -> None:
    poses = start_poses(np.array([0.0, 0.0, 0.025, 1.0, 0.0, 0.0, 0.0]), np.array([0.0, 0.4]))
    assert np.allclose(poses[:, :3], [[0, 0, 0.025]] * 2)
    assert np.allclose(rotation_angle(poses[:, 3:], IDENTITY), [0.0, 0.4])
