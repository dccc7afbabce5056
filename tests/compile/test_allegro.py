"""The Allegro hand: 16 servos on the catalogue joints, v4 proportions, palm-down within reach of the valve."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import load

from dexspec.compile.assets.robots import allegro
from dexspec.compile.model import build, compile_model
from dexspec.compile.sim_task import SimVectorTask
from dexspec.schema.catalog import ROBOTS


@pytest.fixture(scope="module")
def allegro_spec():
    return load("allegro_valve_npg.yaml")


@pytest.fixture(scope="module")
def compiled(allegro_spec):
    info = build(allegro_spec)
    return info, compile_model(info)


def test_sixteen_position_servos_on_the_catalogue_joints(compiled):
    info, m = compiled
    catalog = ROBOTS["allegro"].joints
    assert m.nu == 16 and len(info.joint_names) == 16
    for j, actuator in zip(catalog, info.actuator_names, strict=True):
        jid = m.joint(f"robot/{j.name}").id
        assert m.actuator_trnid[m.actuator(actuator).id, 0] == jid
        np.testing.assert_allclose(m.jnt_range[jid], (j.low, j.high))
        assert m.actuator_gainprm[m.actuator(actuator).id, 0] > 0  # PD: kp > 0, bias -kp q - kd qdot
        assert m.actuator_biasprm[m.actuator(actuator).id, 1] < 0


def test_link_lengths_are_the_allegro_v4s(compiled):
    _, m = compiled
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)

    def anchor(joint):
        return d.xanchor[m.joint(f"robot/{joint}").id]

    for finger in ("index", "middle", "ring"):
        proximal = np.linalg.norm(anchor(f"{finger}_j2") - anchor(f"{finger}_j1"))
        middle = np.linalg.norm(anchor(f"{finger}_j3") - anchor(f"{finger}_j2"))
        tip = d.site_xpos[m.site(f"robot/{finger}_tip_site").id]
        distal = np.linalg.norm(tip - anchor(f"{finger}_j3")) + allegro.TIP_RADIUS
        assert proximal == pytest.approx(0.054, abs=1e-3)
        assert middle == pytest.approx(0.0384, abs=1e-3)
        assert distal == pytest.approx(0.044, abs=2e-3)
    spacing = np.linalg.norm(anchor("index_j0") - anchor("middle_j0"))
    assert spacing == pytest.approx(0.0435, abs=1e-3)


def test_palm_faces_down_and_flexion_curls_the_fingers_towards_the_valve(compiled):
    info, m = compiled
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    palm = m.body("robot/palm").id
    assert d.xmat[palm].reshape(3, 3)[:, 2] @ np.array([0, 0, 1]) > 0.99  # back of the hand up
    tip = m.site("robot/middle_tip_site").id
    before = d.site_xpos[tip].copy()
    d.qpos[m.jnt_qposadr[m.joint("robot/middle_j1").id]] = 1.0
    mujoco.mj_forward(m, d)
    assert d.site_xpos[tip][2] < before[2] - 0.05


@pytest.mark.slow
def test_thousand_random_steps_without_nan_or_warnings(allegro_spec):
    task = SimVectorTask(allegro_spec, 2)
    task.reset(0)
    rng = np.random.default_rng(0)
    for _ in range(1000):
        result = task.step(rng.uniform(-1, 1, size=(2, task.action_size)))
        assert np.all(np.isfinite(result.observation)) and np.all(np.isfinite(result.reward))
    assert task.warnings == 0


def test_the_fingertips_reach_and_turn_the_valve(compiled, allegro_spec):
    """Random finger motions touch the spokes with the fingertips and turn the valve: the task is real."""
    info, m = compiled
    d = mujoco.MjData(m)
    qpos_idx = [m.jnt_qposadr[m.joint(j).id] for j in info.joint_names]
    act = [m.actuator(a).id for a in info.actuator_names]
    d.qpos[qpos_idx] = info.robot.default_qpos
    d.ctrl[act] = info.robot.default_qpos
    mujoco.mj_forward(m, d)
    tips = {m.geom(f"robot/{f}_tip").id for f in (*allegro.FINGERS, "thumb")}
    spokes = {g for g in range(m.ngeom) if m.geom(g).name.startswith("object/spoke")}
    assert len(spokes) == allegro_spec.object.spokes
    assert d.ncon == 0  # the rest pose does not touch the valve
    low, high = info.robot.ctrl_range[:, 0], info.robot.ctrl_range[:, 1]
    rng = np.random.default_rng(1)
    touching = set()
    valve = m.jnt_qposadr[m.joint(info.object_joint).id]
    for _ in range(200):
        d.ctrl[act] = rng.uniform(low, high)
        for _ in range(info.frame_skip):
            mujoco.mj_step(m, d)
            for c in d.contact[: d.ncon]:
                pair = {c.geom1, c.geom2}
                if pair & tips and pair & spokes:
                    touching |= pair & tips
    assert len(touching) == 4, touching  # every finger, the thumb included, reaches the spokes
    assert abs(d.qpos[valve]) > 0.5
