"""`dexspec compile`: one loadable MJCF file that is the task's model, the task's numbers, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import SPECS, load
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.compile.sim_task import SimVectorTask

runner = CliRunner()


@pytest.mark.parametrize(
    "case",
    [("door_npg.yaml",), ("allegro_valve_npg.yaml",), ("valve_npg.yaml", "action=torque"), ("foam_valve_npg.yaml",)],
    ids=lambda c: " ".join(c),
)
def test_writes_one_loadable_file_that_is_the_tasks_model(tmp_path: Path, case):
    out = tmp_path / "sub" / "model.xml"
    result = runner.invoke(app, ["compile", str(SPECS / case[0]), *case[1:], "--mjcf", str(out)])
    assert result.exit_code == 0, result.output
    assert out.is_file() and "wrote" in result.output
    assert sorted(tmp_path.rglob("*")) == sorted([out.parent, out])  # one file, no asset files beside it
    loaded = mujoco.MjModel.from_xml_path(str(out))
    task = SimVectorTask(load(*case), num_envs=1, num_threads=1)
    m = task.model
    assert (loaded.nq, loaded.nv, loaded.nu, loaded.nbody) == (m.nq, m.nv, m.nu, m.nbody)
    assert loaded.opt.timestep == m.opt.timestep
    # The action mode's actuator configuration is in the file, not the builders' defaults.
    np.testing.assert_allclose(loaded.actuator_gainprm, m.actuator_gainprm)
    np.testing.assert_allclose(loaded.actuator_biasprm, m.actuator_biasprm)
    np.testing.assert_allclose(loaded.actuator_ctrlrange, m.actuator_ctrlrange)
    # Same physics: a few steps from the same state agree.
    d1, d2 = mujoco.MjData(loaded), mujoco.MjData(m)
    ctrl = np.random.default_rng(0).uniform(m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
    d1.ctrl[:], d2.ctrl[:] = ctrl, ctrl
    mujoco.mj_step(loaded, d1, 50)
    mujoco.mj_step(m, d2, 50)
    np.testing.assert_allclose(d1.qpos, d2.qpos, atol=1e-9)


def test_torque_mode_file_has_motors():
    task = SimVectorTask(load("valve_npg.yaml", "action=torque"), num_envs=1, num_threads=1)
    ids = task.act_ids
    # so the file test above really checks a rewrite: no PD bias, only the motor's back-EMF (stall torque / no-load)
    assert np.all(task.model.actuator_biasprm[ids, :2] == 0)
    np.testing.assert_allclose(task.model.actuator_biasprm[ids, 2], -3.0 / (77 * 2 * np.pi / 60))


def test_info_prints_sizes_rates_and_frame_skip():
    result = runner.invoke(app, ["compile", str(SPECS / "door_npg.yaml"), "--info", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    task = SimVectorTask(load("door_npg.yaml"), num_envs=1, num_threads=1)
    assert data["observation_size"] == task.observation_size == 27
    assert data["action_size"] == task.action_size == 10
    assert data["control_rate_hz"] == 10.0
    assert data["timestep_s"] * data["frame_skip"] == pytest.approx(0.1)
    text = runner.invoke(app, ["compile", str(SPECS / "valve_npg.yaml"), "robot.control_rate=40Hz", "--info"])
    assert text.exit_code == 0
    fast = SimVectorTask(load("valve_npg.yaml", "robot.control_rate=40Hz"), num_envs=1, num_threads=1)
    assert fast.control_period == pytest.approx(0.025)
    assert "40 Hz" in text.output and f"frame skip {fast.frame_skip}\n" in text.output
    assert "observation     20" in text.output


def test_bad_spec_and_missing_file_are_clear_errors(tmp_path: Path):
    bad = runner.invoke(app, ["compile", str(SPECS / "valve_npg.yaml"), "robot.control_rate=fast", "--info"])
    assert bad.exit_code == 1
    assert "robot.control_rate" in bad.output and "Traceback" not in bad.output
    missing = runner.invoke(app, ["compile", str(tmp_path / "nope.yaml"), "--info"])
    assert missing.exit_code == 2
    assert "no such spec file" in missing.output


def test_a_hardware_spec_exports_the_simulated_twin_the_emulator_runs(tmp_path: Path):
    from dexspec.hardware.emulator.physics import MujocoPlant

    out = tmp_path / "twin.xml"
    result = runner.invoke(app, ["compile", str(SPECS / "valve_hw.yaml"), "action=velocity", "--mjcf", str(out)])
    assert result.exit_code == 0, result.output
    assert "simulated twin" in result.stderr and "emulator" in result.stderr
    loaded = mujoco.MjModel.from_xml_path(str(out))
    spec = load("valve_hw.yaml", "action=velocity")
    plant = MujocoPlant(spec, np.zeros(9)).model  # what the bus emulator (emulator://mujoco) steps
    assert (loaded.nq, loaded.nv, loaded.nu, loaded.nbody) == (plant.nq, plant.nv, plant.nu, plant.nbody)
    # the servos' own position control, whatever the spec's action mode
    np.testing.assert_allclose(loaded.actuator_gainprm, plant.actuator_gainprm)
    np.testing.assert_allclose(loaded.actuator_biasprm, plant.actuator_biasprm)
