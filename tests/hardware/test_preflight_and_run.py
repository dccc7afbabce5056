"""`validate --hardware` preflight and a short hardware-in-the-loop training run against the emulator."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from dexspec.hardware.driver.preflight import estimate_robot_time_s, run_preflight
from hardware.hardware_helpers import hw_spec


def test_preflight_passes_against_the_emulator():
    assert run_preflight(hw_spec()) == []


def test_preflight_names_a_missing_id_and_an_out_of_range_joint():
    problems = run_preflight(hw_spec(port="emulator://first_order?lockstep=1&missing=21&bias=12:3.0"))
    assert any("servo id 21 (joint f1_mid) does not answer ping" in p for p in problems)
    assert any("servo id 12 (joint f0_tip) reads" in p and "outside its limits" in p for p in problems)
    assert len(problems) == 2


def test_preflight_reports_wrong_model_and_missing_object_servo():
    problems = run_preflight(hw_spec(port="emulator://first_order?lockstep=1&model=30:1020&missing=50"))
    assert any("servo id 30" in p and "1020" in p and "expected 1030" in p for p in problems)
    assert any("object servo id 50" in p for p in problems)


def test_preflight_unopenable_port_is_one_clear_line():
    (problem,) = run_preflight(hw_spec(port="/dev/does-not-exist"))
    assert "cannot open port /dev/does-not-exist" in problem


@pytest.mark.realtime
def test_preflight_never_enables_torque():  # a pty emulator: the preflight as it talks to a real port
    from dexspec.hardware.emulator import Emulator

    spec = hw_spec()
    with Emulator(spec, plant="first_order") as emu:
        assert run_preflight(spec, port=emu.port) == []
        assert emu.torque_log == [] and emu.goal_log == []


def test_robot_time_estimate_scales_with_the_run():
    from dexspec.hardware.driver.preflight import estimate_reset_s

    short, long = hw_spec("algorithm.iterations=10"), hw_spec("algorithm.iterations=20")
    reset = estimate_reset_s(short)
    assert 1.0 < reset < 10.0  # lift, object back by 180 deg, return, settle
    # 10 more iterations = 10 x (150 training + 10 evaluation episodes) x (40 steps x 0.1 s + one reset)
    assert estimate_robot_time_s(long) - estimate_robot_time_s(short) == pytest.approx(10 * 160 * (4.0 + reset))


@pytest.mark.slow
def test_two_npg_iterations_against_the_emulator_write_the_same_run_folder_as_sim(tmp_path, monkeypatch):
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train

    # lockstep emulator at 4 Hz: a loaded CI host cannot trip the watchdog; this test is about the run folder.
    tiny = [
        "algorithm.iterations=2",
        "algorithm.trajectories_per_iter=2",
        "algorithm.horizon=5",
        "evaluation.rollouts=1",
        "++evaluation.chance=false",  # the chance level's 2 x 100 rollouts would take 10 minutes at 4 Hz
        "robot.control_rate=4Hz",
    ]
    from dexspec.hardware.driver import task as hw_task

    hw = hw_spec(*tiny, port="emulator://mujoco?lockstep=1")
    goals: list = []
    real_init = hw_task.HardwareTask.__init__

    def spy(self, *a, **k):  # keep a handle on the emulator the run starts, to read its goal log afterwards
        real_init(self, *a, **k)
        goals.append(self.emulator)

    monkeypatch.setattr(hw_task.HardwareTask, "__init__", spy)
    summary = train(hw, tmp_path / "hw", make_task, quiet=True)  # exactly what `dexspec run` calls
    assert len(goals) == 1  # training and evaluation episodes ran on the one (emulated) robot
    assert hw_task._OPEN == {}  # and it was closed at the end
    received = [g for g in goals[0].goal_log if g.id != 50]
    assert len(received) >= 9 * (2 + 2 + 1) * 5  # every random-baseline, training and evaluation step reached all nine
    from conftest import SPECS

    from dexspec.schema.loader import load_spec

    sim = load_spec(SPECS / "valve_npg.yaml", tiny)
    train(sim, tmp_path / "sim", make_task, quiet=True)
    hw_files = sorted(p.relative_to(tmp_path / "hw").as_posix() for p in (tmp_path / "hw").rglob("*"))
    sim_files = sorted(p.relative_to(tmp_path / "sim").as_posix() for p in (tmp_path / "sim").rglob("*"))
    assert hw_files == sim_files
    assert summary["finished"] and summary["iterations"] == 2
    with open(tmp_path / "hw" / "metrics.csv") as fh:
        rows = list(csv.DictReader(fh))
    with open(tmp_path / "sim" / "metrics.csv") as fh:
        assert list(csv.DictReader(fh))[0].keys() == rows[0].keys()
    assert [r["iteration"] for r in rows] == ["1", "2"]
    # robot time: steps x control period plus the resets the scripted reset really took
    assert float(rows[-1]["robot_s"]) > float(rows[-1]["env_steps"]) / 10.0
    assert json.loads((tmp_path / "hw" / "summary.json").read_text())["spec_name"] == "valve_npg"


@pytest.mark.slow
def test_a_fault_mid_run_keeps_finished_iterations_and_the_run_resumes(tmp_path):
    from dexspec.hardware.driver.safety import SafetyStop
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train

    spec = hw_spec(
        "algorithm.iterations=2",
        "algorithm.trajectories_per_iter=1",
        "algorithm.horizon=4",
        "evaluation.rollouts=1",
        "++evaluation.chance=false",  # a 1-episode random baseline, not the chance level's 2 x 100 rollouts
        "robot.control_rate=4Hz",
    )
    task = make_task(spec, 1)
    steps = {"n": 0}
    step = task.step

    def faulty_step(action):
        steps["n"] += 1
        if steps["n"] == 4 * (1 + 1 + 1) + 2:  # random baseline + iteration 1 (train, eval) done, then 2 steps
            task.emulator.faults.overload_ids = {31}
        return step(action)

    task.step = faulty_step
    try:
        with pytest.raises(SafetyStop, match="servo 31.*overload"):
            train(spec, tmp_path / "run", make_task, quiet=True)
        rows = list(csv.DictReader(open(tmp_path / "run" / "metrics.csv")))
        assert [r["iteration"] for r in rows] == ["1"]  # iteration 1 is kept, checkpointed
        assert (tmp_path / "run" / "checkpoints" / "latest.pt").exists()
        # the stop is latched: resuming on the same open task does not switch torque back on by itself
        with pytest.raises(SafetyStop, match="Torque stays off until a person"):
            train(spec, tmp_path / "run", make_task, resume=True, quiet=True)
        # a person fixes the servo (here: the fault clears and the servo is rebooted), clears the stop, resumes
        task.emulator.faults.overload_ids = set()
        assert task.bus.reboot(31)
        task.safety.clear_stop("servo 31 rebooted, robot checked")
        summary = train(spec, tmp_path / "run", make_task, resume=True, quiet=True)
    finally:
        task.close()
    assert summary["finished"] and summary["iterations"] == 2
    rows2 = list(csv.DictReader(open(tmp_path / "run" / "metrics.csv")))
    assert [r["iteration"] for r in rows2] == ["1", "2"] and rows2[0] == rows[0]


@pytest.mark.slow
def test_object_servo_resets_the_valve_then_lets_it_spin():
    from dexspec.hardware.driver.task import HardwareTask

    task = HardwareTask(hw_spec(port="emulator://mujoco?lockstep=1"))
    emu = task.emulator
    try:
        with emu._lock:
            emu.plant.set_object_angle(2.0)  # where the last episode left the valve
        obs = task.reset(seed=0, init_angle=0.5)
        assert abs(obs[0, 9] - 0.5) < 0.06  # object_angle observation: back at the requested start
        assert not emu.torque_enabled()[50]  # disengaged for the episode
        with emu._lock:
            emu.plant.data.qvel[emu.plant._obj_d] = 3.0  # a finger flicks the valve
        task.step(np.zeros(9))
        assert emu.object_angle() > 0.5 + 0.05  # nothing holds it: it turned
    finally:
        task.close()


@pytest.mark.slow
def test_box_station_resets_with_a_finger_resting_on_the_box_and_steps():
    from dexspec.launch.tasks import make_task

    task = make_task(hw_spec(name="box_npg.yaml", port="emulator://mujoco?lockstep=1"), 1)
    try:
        obs = task.reset(seed=0)
        assert obs.shape == (1, task.observation_size)
        step = task.step(np.zeros((1, 9)))
        assert step.reward.shape == (1,) and np.isfinite(step.observation).all()
    finally:
        task.close()


def test_preflight_rejects_a_calibration_of_the_wrong_length():
    spec = hw_spec()  # validation refuses this already; the driver must not trust that it ran
    spec.hardware.calibration.scale = [1.0, 1.0]
    (problem,) = run_preflight(spec)
    assert problem == "hardware.calibration.scale: expected 9 values (one per motor id), got 2"


def test_robot_time_estimate_includes_the_chance_level_and_a_confirmation():
    from dexspec.hardware.driver.preflight import estimate_reset_s

    on = "++evaluation.chance=on"  # opt-in on hardware
    small, large = hw_spec("++evaluation.confirm_rollouts=40", on), hw_spec("++evaluation.confirm_rollouts=100", on)
    episode = 4.0 + estimate_reset_s(small)
    # random policy + initial policy + one confirmation, each confirm_rollouts episodes of robot time
    assert estimate_robot_time_s(large) - estimate_robot_time_s(small) == pytest.approx(3 * 60 * episode)
    for chance in ("false", "auto"):  # auto: off on hardware
        without = hw_spec("++evaluation.confirm_rollouts=40", f"++evaluation.chance={chance}")
        assert estimate_robot_time_s(small) - estimate_robot_time_s(without) == pytest.approx((80 - 50) * episode)
