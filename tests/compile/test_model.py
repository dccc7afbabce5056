"""Model assembly: registries, timing, commanded ranges, names the other parts rely on."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import load

from dexspec.compile import model
from dexspec.compile.assets.robots import dclaw


@pytest.mark.parametrize("rate", [10.0, 30.0, 40.0, 7.0, 1000.0])
def test_timestep_times_frame_skip_is_the_control_period(rate):
    dt, skip = model.timing(rate, model.DEFAULT_MAX_TIMESTEP)
    assert dt <= model.DEFAULT_MAX_TIMESTEP + 1e-15
    assert abs(dt * skip - 1.0 / rate) < 1e-12


def test_compiled_names_follow_the_documented_prefixes(valve_spec):
    info = model.build(valve_spec)
    m = model.compile_model(info)
    assert info.joint_names[0] == "robot/f0_base" and len(info.joint_names) == 9
    assert info.object_joint == "object/hinge"
    for name in info.joint_names + (info.object_joint,):
        assert m.joint(name).id >= 0
    for name in info.actuator_names:
        assert m.actuator(name).id >= 0
    for site in info.fingertip_sites:
        assert m.site(site).id >= 0
    assert m.opt.timestep * info.frame_skip == pytest.approx(valve_spec.control_period, abs=1e-12)


def test_joint_limits_override_the_commanded_range():
    spec = load("valve_npg.yaml", "+robot.joint_limits.f1_mid=[-30deg,45deg]")
    parts = dclaw.build(spec)
    np.testing.assert_allclose(parts.ctrl_range[4], [-math.pi / 6, math.pi / 4])
    np.testing.assert_allclose(parts.ctrl_range[1], [-math.pi / 3, math.pi / 3])  # ROBEL's middle-joint range


def test_unknown_joint_in_joint_limits_is_a_clear_error():
    spec = load("valve_npg.yaml")
    from dexspec.schema.models import AngleRange

    spec.robot.joint_limits = {"f9_mid": AngleRange(low=0.0, high=1.0)}
    with pytest.raises(ValueError, match="unknown joint 'f9_mid'"):
        dclaw.build(spec)


def test_unregistered_or_missing_builders_are_named():
    with pytest.raises(model.ModelBuildError, match="no robot builder for 'hexapod'"):
        model._load_builder(model.builders("robot"), "robot", "hexapod")
    registry = {"ghost": "dexspec.compile.robots.ghost"}
    with pytest.raises(model.ModelBuildError, match="not implemented yet"):
        model._load_builder(registry, "robot", "ghost")


def test_gains_from_the_spec_reach_the_actuators():
    from dexspec.compile.sim_task import SimVectorTask

    task = SimVectorTask(load("valve_npg.yaml", "+robot.gains.kp=3.0", "+robot.gains.kd=0.2"), 1)
    ids = task.act_ids
    np.testing.assert_allclose(task.model.actuator_gainprm[ids, 0], 3.0)
    np.testing.assert_allclose(task.model.actuator_biasprm[ids, 1], -3.0)
    np.testing.assert_allclose(task.model.actuator_biasprm[ids, 2], -0.2)


def test_inverse_kinematics_reaches_its_targets(valve_spec):
    import mujoco

    info = model.build(valve_spec)
    m = model.compile_model(info)
    d = mujoco.MjData(m)
    qi = model.joint_qpos_index(m, info.joint_names)
    az = np.array([[dclaw.finger_azimuth(i) + math.radians(a) for i, a in enumerate((-25, 10, 25))]])
    q = dclaw.inverse_kinematics(az, np.full((1, 3), 0.07), np.array([[0.045, 0.06, 0.075]]))
    assert np.all(np.abs(q[0]) <= np.tile([0.48, math.pi / 3, math.pi / 2], 3))  # targets inside ROBEL's ranges
    d.qpos[qi] = q[0]
    mujoco.mj_kinematics(m, d)
    for i, (a, h) in enumerate(zip(az[0], (0.045, 0.06, 0.075), strict=True)):
        p = d.site(info.fingertip_sites[i]).xpos
        np.testing.assert_allclose(p, [0.07 * math.cos(a), 0.07 * math.sin(a), h], atol=1e-9)
