"""The scripted controllers really manipulate the objects through contacts, within one episode."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import load

from dexspec.compile.sim_task import SimVectorTask
from dexspec.demos.scripted import make_scripted_controller


def _run(spec, n: int = 2, seed: int = 3, init_angle: float | None = None, horizon: int | None = None):
    task = SimVectorTask(spec, n)
    controller = make_scripted_controller(spec)
    controller.reset(seed)
    obs = task.reset(seed, init_angle=init_angle)
    start = task._qpos[:, task.obj_qpos].copy()
    signals = []
    for t in range(horizon or spec.algorithm.horizon):
        result = task.step(controller.act(obs, t))
        obs = result.observation
        signals.append(result.success_signal)
    return task, start, result.info["object_angle"], task.episode_success(np.array(signals))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["valve_npg.yaml", "foam_valve_npg.yaml"])
def test_finger_gait_turns_the_valve_to_the_goal(name):
    spec = load(name)
    task, start, end, success = _run(spec)
    assert np.all(end - start > math.radians(90))
    assert np.all(success), np.degrees(end)
    assert task.warnings == 0


@pytest.mark.slow
def test_finger_gait_works_from_the_wide_initial_range():
    """From the whole [-45, 45] deg range within the 60-step demos that README's command generates (slow demos:
    at the real joint speed limit, starts below about -10 deg need a third stroke); from 0 and above within the
    learner's 40 steps."""
    spec = load("valve_dapg_wide.yaml")
    for angle in (-math.pi / 4, -math.pi / 12, 0.0, math.pi / 4):
        _, _, end, success = _run(spec, n=1, init_angle=angle, horizon=60)
        assert success.all(), (angle, np.degrees(end))
    for angle in (0.0, math.pi / 4):
        _, _, end, success = _run(spec, n=1, init_angle=angle)
        assert success.all(), (angle, np.degrees(end))


def test_gait_under_randomized_physics():
    _, start, end, success = _run(load("valve_npg.yaml", "sim2real=B"), n=4)
    assert np.all(end - start > math.radians(90))


def test_box_is_rolled_past_90_degrees():
    spec = load("box_npg.yaml")
    _, start, end, success = _run(spec)
    assert np.all(end - start > math.radians(90)), np.degrees(end)
    assert np.all(success)


@pytest.mark.slow
def test_box_roll_survives_execution_noise():
    """Demos are generated with noise on the executed action (DART-style): a controller that only works on the
    nominal trajectory yields few, one-sided demos. The closed loop must re-plan from where the tip and box are:
    on the faithful claw the box demos are 60 steps at execution noise 0.05 (`dexspec demos generate
    specs/box_dapg.yaml --horizon 60 --execution-noise 0.05`), and 28 of these 32 episodes succeed (0.875); at 40
    steps / 0.05 it is 0.78, at 0.1 noise 0.78 over 60 steps and 0.1 over 40."""
    spec = load("box_npg.yaml")
    n = 32
    task = SimVectorTask(spec, n)
    controller = make_scripted_controller(spec)
    controller.reset(11)
    obs = task.reset(11)
    rng = np.random.default_rng(11)
    signals = []
    for t in range(60):
        action = controller.act(obs, t)
        result = task.step(np.clip(action + 0.05 * rng.standard_normal(action.shape), -1.0, 1.0))
        obs = result.observation
        signals.append(result.success_signal)
    success = task.episode_success(np.array(signals))
    assert success.mean() >= 0.8, success.mean()
    assert task.warnings == 0


def test_fingertip_forward_kinematics_matches_the_simulator():
    """The box controller picks its stage from where the tip really is, computed from the joint angles."""
    import mujoco

    from dexspec.demos.scripted import tip_positions

    spec = load("box_npg.yaml")
    task = SimVectorTask(spec, 1)
    m, d = task.model, mujoco.MjData(task.model)
    rng = np.random.default_rng(0)
    sites = [m.site(f"robot/f{i}_tip_site").id for i in range(3)]
    for _ in range(5):
        q = rng.uniform([-0.45, -2.0, -2.0] * 3, [1.35, 2.0, 2.0] * 3)
        d.qpos[:] = 0
        d.qpos[task.qpos_idx] = q
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(tip_positions(q[None])[0], d.site_xpos[sites], atol=1e-9)


def test_box_controller_rolls_back_an_overshoot():
    """Closed loop on the box angle: started past the goal, it rolls the box back into the success band."""
    spec = load("box_npg.yaml")
    _, _, end, success = _run(spec, n=1, init_angle=math.radians(250))
    assert success.all(), np.degrees(end)
    assert abs(end[0] - math.pi) < math.radians(20), np.degrees(end)


def test_foam_spokes_bend_under_the_fingers():
    import mujoco

    spec = load("foam_valve_npg.yaml")
    task = SimVectorTask(spec, 1)
    controller = make_scripted_controller(spec)
    controller.reset(0)
    obs = task.reset(0)
    m = task.model
    d = mujoco.MjData(m)
    rotor = m.body("object/rotor").id

    def in_rotor_frame() -> np.ndarray:
        task.batch.get_data(0, d)
        mujoco.mj_forward(m, d)
        return (d.flexvert_xpos - d.xpos[rotor]) @ d.xmat[rotor].reshape(3, 3)

    rest = in_rotor_frame()
    bend = 0.0
    for t in range(20):
        obs = task.step(controller.act(obs, t)).observation
        bend = max(bend, float(np.abs(in_rotor_frame() - rest).max()))
    assert bend > 0.005  # more than 5 mm of deformation relative to the hub: the spokes are soft
    assert bend < 0.05  # but they stay attached and keep their shape


def test_scripted_controllers_refuse_a_non_position_action_mode():
    """Their outputs are joint-position targets; under another mode they would be read as something else."""
    for name in ("valve_npg.yaml", "box_npg.yaml", "door_npg.yaml"):
        with pytest.raises(ValueError, match="use action=position"):
            make_scripted_controller(load(name, "action=velocity"))
