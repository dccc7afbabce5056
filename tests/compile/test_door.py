"""The door task: an articulated arm carries the claw, the flexible handle can be hooked and the door pulled open."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from conftest import load

from dexspec.compile.assets.robots import sawyer_dclaw
from dexspec.compile.model import build, compile_model
from dexspec.compile.sim_task import SimVectorTask
from dexspec.demos.scripted import make_scripted_controller


@pytest.fixture(scope="module")
def door_spec():
    return load("door_npg.yaml")


def _episode(spec, act, n: int = 2, seed: int = 0):
    task = SimVectorTask(spec, n)
    obs = task.reset(seed)
    signals, angles, wrist = [], [], []
    for t in range(spec.algorithm.horizon):
        result = task.step(act(obs, t))
        obs = result.observation
        signals.append(result.success_signal)
        angles.append(result.info["object_angle"])
        wrist.append(task.state().site("wrist").copy())
    return task, np.array(signals), np.array(angles), np.array(wrist)


def test_scripted_pull_opens_the_door_past_30_degrees_in_one_episode(door_spec):
    controller = make_scripted_controller(door_spec)
    controller.reset(0)
    task, signals, angles, _ = _episode(door_spec, controller.act)
    assert np.all(angles.max(axis=0) > math.radians(30)), np.degrees(angles.max(axis=0))
    assert np.all(task.episode_success(signals))
    assert task.warnings == 0


def test_pulling_without_hooking_the_handle_leaves_the_door_shut(door_spec):
    """The same arm motion with straight fingers slides off the bar: the opening comes from the hooked contact."""
    controller = make_scripted_controller(door_spec)
    controller.reset(0)

    def straight_fingers(obs, t):
        a = controller.act(obs, t)
        q = controller.low + (a + 1) / 2 * (controller.high - controller.low)
        q[:, :9] = 0.0
        return controller.normalize(q)

    task, signals, angles, _ = _episode(door_spec, straight_fingers)
    assert np.all(angles.max(axis=0) < math.radians(5)), np.degrees(angles.max(axis=0))
    assert not np.any(task.episode_success(signals))


def test_the_hand_rides_on_an_articulated_arm_not_on_a_slide(door_spec):
    info = build(door_spec)
    m = compile_model(info)
    body = m.body("robot/hand/plate").id
    chain = []
    while body != 0:
        chain += [m.jnt_type[j] for j in range(m.njnt) if m.jnt_bodyid[j] == body]
        body = m.body_parentid[body]
    assert len(chain) == 3  # shoulder, elbow, wrist pitch
    assert all(t == mujoco.mjtJoint.mjJNT_HINGE for t in chain)
    # The wrist_x set-point joint carries no geometry and no mass of the hand.
    carriage = m.jnt_bodyid[m.joint("robot/wrist_x").id]
    assert not np.any(m.body_parentid[1:] == carriage)
    assert m.body_mass[carriage] < 0.01
    assert not np.any(m.geom_bodyid == carriage)


def test_commanded_wrist_x_moves_the_wrist_level_at_constant_height(door_spec):
    spec = door_spec
    task = SimVectorTask(spec, 1)
    task.reset(0)
    low, high = task.info.robot.ctrl_range[-1]
    shoulder = task.model.joint("robot/shoulder").id
    heights, xs, pitch = [], [], []
    for x in (low, 0.5 * (low + high), high, low):
        a = np.zeros((1, task.action_size))
        a[0, :9] = -0.6  # fingers out of the way
        a[0, -1] = 2 * (x - low) / (high - low) - 1
        for _ in range(15):
            task.step(a)
        w = task.state().site("wrist")[0]
        heights.append(w[2])
        xs.append((x, w[0]))
        q = task._qpos[0]
        m = task.model
        pitch.append(sum(q[m.jnt_qposadr[m.joint(f"robot/{j}").id]] for j in ("shoulder", "elbow", "wrist")))
    assert np.ptp(heights) < 0.003, heights
    for target, actual in xs:
        assert abs(target - actual) < 0.005, xs
    assert np.max(np.abs(pitch)) < 0.01  # the hand stays level
    assert task._qpos[0, task.model.jnt_qposadr[shoulder]] > 0.05
    assert task.warnings == 0


def test_ik_polynomial_matches_the_exact_inverse_kinematics():
    low, high = -0.10, 0.30
    coef = sawyer_dclaw.ik_polynomial(low, high, sawyer_dclaw.DEFAULT_X)
    xs = np.linspace(low, high, 101)
    exact = sawyer_dclaw.shoulder_angle(xs) - sawyer_dclaw.shoulder_angle(sawyer_dclaw.DEFAULT_X)
    fitted = np.polynomial.polynomial.polyval(xs - sawyer_dclaw.DEFAULT_X, coef)
    # Wrist height error of the two-link arm for this angle error: 2 L sin(q) dq.
    height_error = 2 * sawyer_dclaw.LINK * np.abs(fitted - exact)
    assert height_error.max() < 1e-3


def test_the_handle_bends_under_a_sideways_push_while_the_door_stays_shut(door_spec):
    info = build(door_spec)
    m = compile_model(info)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    handle = m.site(info.sites["handle"]).id
    bar_body = m.site_bodyid[handle]
    start = d.site_xpos[handle].copy()
    # 1 N sideways on the grip bar, in the direction whose moment presses the door against its frame.
    d.xfrc_applied[bar_body, :3] = (0.0, -1.0, 0.0)
    for _ in range(400):
        mujoco.mj_step(m, d)
    moved = d.site_xpos[handle] - start
    door = d.qpos[m.jnt_qposadr[m.joint(info.object_joint).id]]
    assert moved[1] < -0.005  # bends by more than 5 mm
    assert abs(door) < math.radians(1)
    balls = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL]
    assert len(balls) == 2 and np.all(m.jnt_stiffness[balls] > 0)


def test_door_angle_is_the_opening_and_the_frame_stops_it_at_closed(door_spec):
    info = build(door_spec)
    m = compile_model(info)
    d = mujoco.MjData(m)
    hinge = m.joint(info.object_joint).id
    assert m.jnt_range[hinge][0] == 0.0 and m.jnt_limited[hinge]
    handle = m.site(info.sites["handle"]).id
    mujoco.mj_forward(m, d)
    closed_x = d.site_xpos[handle][0]
    d.qpos[m.jnt_qposadr[hinge]] = math.radians(30)
    mujoco.mj_forward(m, d)
    assert d.site_xpos[handle][0] < closed_x - 0.1  # opening brings the handle towards the robot (-x)


@pytest.mark.slow
def test_thousand_random_steps_without_nan_or_warnings(door_spec):
    task = SimVectorTask(door_spec, 2)
    task.reset(1)
    rng = np.random.default_rng(1)
    for _ in range(1000):
        result = task.step(rng.uniform(-1, 1, size=(2, task.action_size)))
        assert np.all(np.isfinite(result.observation)) and np.all(np.isfinite(result.reward))
    assert task.warnings == 0


@pytest.mark.parametrize("kp_scale, kd_scale", [(1.0, 1.0), (0.7, 1.3), (1.3, 0.7)])
def test_wrist_servo_moves_smoothly_without_chatter(door_spec, kp_scale, kd_scale):
    """A step of the wrist set-point gives a smooth, monotone approach, also with randomized gains."""
    info = build(door_spec)
    m = compile_model(info)
    wid = m.actuator("robot/wrist_x").id
    m.actuator_gainprm[wid, 0] *= kp_scale
    m.actuator_biasprm[wid, 1] *= kp_scale
    m.actuator_biasprm[wid, 2] *= kd_scale
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    d.ctrl[wid] = 0.2
    wrist = m.site(info.sites["wrist"]).id
    xs, forces = [], []
    for _ in range(300):
        mujoco.mj_step(m, d)
        xs.append(d.site_xpos[wrist][0])
        forces.append(d.actuator_force[wid])
    flips = np.sum(np.diff(np.sign(np.diff(xs))) != 0)
    assert flips <= 4, flips  # at most a small overshoot, no bang-bang
    assert np.sum(np.abs(np.diff(forces)) > 100) == 0  # never jumps between the force limits
    assert abs(xs[-1] - 0.2) < 0.005


def test_scripted_pull_is_robust_to_randomized_gains_and_friction():
    spec = load(
        "door_npg.yaml",
        "+randomization.kp=[0.7,1.3]",
        "+randomization.kd=[0.7,1.3]",
        "+randomization.friction=[0.7,1.3]",
    )
    controller = make_scripted_controller(spec)
    controller.reset(3)
    task, signals, angles, _ = _episode(spec, controller.act, n=8, seed=3)
    assert np.ptp(task.physics_parameters["kp"]) > 0.2  # the envs really differ
    assert np.all(task.episode_success(signals)), np.degrees(angles.max(axis=0))
