"""A free object's goal orientation in the spec language: its forms, and the term kinds the schema's checks use."""

from __future__ import annotations

import math

import pytest
from pydantic import ValidationError

from dexspec.schema.goal import Goal


def test_euler_goal_composes_as_mujoco_does() -> None:
    import mujoco
    import numpy as np

    angles = [0.3, -0.7, 1.2]
    expected = np.zeros(4)
    mujoco.mju_euler2Quat(expected, np.asarray(angles), "xyz")  # the mount's convention (objects/mjcf.py)
    assert np.allclose(Goal(euler=angles).quaternion, expected)
    q = Goal.model_validate({"euler": ["0deg", "0deg", "90deg"]}).quaternion  # units as every angle field
    assert q == pytest.approx((math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)))
    assert Goal(orientation=[2.0, 0.0, 0.0, 0.0]).quaternion == (1.0, 0.0, 0.0, 0.0)  # normalized


def test_one_goal_form_and_no_zero_quaternion() -> None:
    with pytest.raises(ValidationError, match="give one goal, got orientation and euler"):
        Goal(orientation=[1, 0, 0, 0], euler=[0, 0, 0])
    with pytest.raises(ValidationError, match="nonzero length"):
        Goal(orientation=[0, 0, 0, 0])
    with pytest.raises(ValidationError, match="unknown unit .m. for an angle"):
        Goal.model_validate({"euler": [0, 0, "90m"]})
    assert Goal(euler=[0, 0, 1.0]).model_dump() == {"euler": [0.0, 0.0, 1.0]}  # the default angle is left out


def test_the_schemas_copies_of_the_state_observations_match_the_terms() -> None:
    from dexspec.core.terms.declare import OBJECT_POSE, OBJECT_STATE
    from dexspec.schema.object_file import ANGLE_OBSERVATIONS, POSE_OBSERVATIONS

    assert (ANGLE_OBSERVATIONS, POSE_OBSERVATIONS) == (OBJECT_STATE, OBJECT_POSE)
