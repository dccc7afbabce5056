"""The MuJoCo Warp engine (``sim.engine: warp``) against the C engine: same spec, same actions, same trajectories.

Warp runs on its CPU device here (no GPU in CI). Its kernels compile once per machine (about 30 s, cached on disk
by Warp), so each spec's two tasks are built once per module. Validation tests run without MuJoCo Warp installed.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
from conftest import SPECS, load
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.schema import semantic

needs_warp = pytest.mark.skipif(
    not semantic.warp_installed(),
    reason="MuJoCo Warp is not installed (pip install 'dexspec[warp]'): the warp engine cannot be compared",
)
N = 4  # worlds per engine

# spec, overrides, how the actions are made, tolerance (rad) on joint and object angles over the full episode.
# Measured divergence (max over 4 worlds and the whole episode, joint / object angle, rad): valve 9e-6 / 2e-5, wide
# 6e-6 / 2e-5, valve sim2real=B 1.5e-3 / 1.6e-3, box 5e-7 / 7e-7, allegro 2e-4 / 2e-4, door 2e-2 / 8e-3. The engines
# share model, controls, solver and integrator; what differs is float32 against float64 and MuJoCo Warp's own
# collision routines, whose tiny differences grow at each contact event: most on the door (an arm on joint equality
# constraints, a hand pulling a compliant handle). The tolerances sit 2.5-10000x above the measured divergence and
# below what a real bug gives on the same actions, checked by patching the Warp task: a frame skip one short fails
# every case (after the first step by 7e-3-7e-2, over the episode by 1.6e-2-1.1 rad), a set point that jumps
# instead of ramping fails every claw case (first step 6e-2), a reset that keeps the velocities fails every case
# (first step 1.3e-4-1.2e-2), one that ignores the start angle every case (reset state 2.6e-2-0.62), and
# randomization not reaching the device the sim2real case (first step 5.4e-2).
CASES = {
    "valve_npg": ("valve_npg.yaml", (), "scripted", 5e-3),
    "valve_dapg_wide": ("valve_dapg_wide.yaml", (), "scripted", 5e-3),  # start angles over [-45, 45] deg
    "valve_npg_sim2real_B": ("valve_npg.yaml", ("sim2real=B",), "scripted", 5e-3),  # per-world kp, kd, friction
    "box_npg": ("box_npg.yaml", (), "scripted", 5e-3),
    "valve_npg_measured_anchor": ("valve_npg.yaml", ("++robot.goal_anchor=measured",), "scripted", 5e-3),
    "door_npg": ("door_npg.yaml", (), "scripted", 5e-2),
    "allegro_valve_npg": ("allegro_valve_npg.yaml", (), "gaussian", 5e-3),  # no scripted controller for Allegro
}
RESET_TOL = 1e-6  # rad: a reset state is the start pose and angle rounded to float32, nothing else
FIRST_STEP_TOL = 1e-4  # rad: one control step from rest, before any contact has had time to amplify a difference


@pytest.fixture(scope="module")
def engines():
    """Case name -> (spec, C task, Warp task), built on first use and kept for the module."""
    from dexspec.compile.sim_task import SimVectorTask
    from dexspec.compile.warp_task import WarpVectorTask

    built: dict[str, tuple] = {}

    def get(case: str):
        if case not in built:
            name, overrides, _, _ = CASES[case]
            spec = load(name, *overrides)
            built[case] = (spec, SimVectorTask(spec, N, num_threads=1), WarpVectorTask(spec, N))
        return built[case]

    return get


def _actions(spec, task, how: str, seed: int) -> np.ndarray:
    """(T, N, act) actions of one episode: the scripted controller closed-loop on ``task`` with execution noise
    (contact with the object all episode long), or Gaussian actions like an initial policy's."""
    rng = np.random.default_rng(seed)
    shape = (spec.algorithm.horizon, task.num_envs, task.action_size)
    if how == "gaussian":
        return np.clip(rng.normal(0.0, 0.6, shape), -1.0, 1.0)
    from dexspec.demos.scripted import make_scripted_controller

    controller = make_scripted_controller(spec)
    obs = task.reset(seed)
    controller.reset(seed)
    actions = np.empty(shape)
    for t in range(shape[0]):
        actions[t] = np.clip(controller.act(obs, t) + 0.1 * rng.standard_normal(shape[1:]), -1.0, 1.0)
        obs = task.step(actions[t]).observation
    return actions


def _episode(task, seed: int, actions: np.ndarray) -> dict[str, np.ndarray]:
    """Joint angles, object angle, rewards and success of one episode under ``actions``, the reset state first."""
    task.reset(seed)
    start = task.state()
    q, angle, reward, signal = [start.qpos], [start.object_angle], [], []
    for a in actions:
        r = task.step(a)
        q.append(r.info["qpos"])
        angle.append(r.info["object_angle"])
        reward.append(r.reward)
        signal.append(r.success_signal)
    return {
        "qpos": np.array(q),
        "angle": np.array(angle),
        "return": np.sum(reward, axis=0),
        "success": task.episode_success(np.array(signal)),
    }


@needs_warp
@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_warp_trajectories_agree_with_the_c_engine_over_a_full_episode(engines, case):
    """Same spec, seed and actions: the Warp engine's joint and object angles stay within the case's tolerance of
    the C engine's for a whole episode (see CASES for the measured divergence and why the tolerance is what it is),
    start from the same reset state, agree after the first control step, and give the same episode outcome."""
    spec, c, w = engines(case)
    _, _, how, tol = CASES[case]
    seed = 7
    actions = _actions(spec, c, how, seed)
    for _ in range(5):  # leave the warp worlds moving: the reset must clear it all
        w.step(actions[0])
    a, b = _episode(c, seed, actions), _episode(w, seed, actions)
    assert np.abs(a["angle"] - a["angle"][0]).max() > 0.1, "the actions never moved the object: nothing was compared"
    np.testing.assert_allclose(b["qpos"][0], a["qpos"][0], atol=RESET_TOL)
    np.testing.assert_allclose(b["angle"][0], a["angle"][0], atol=RESET_TOL)
    np.testing.assert_allclose(b["qpos"][1], a["qpos"][1], atol=FIRST_STEP_TOL)
    np.testing.assert_allclose(b["qpos"], a["qpos"], atol=tol)
    np.testing.assert_allclose(b["angle"], a["angle"], atol=tol)
    np.testing.assert_allclose(b["return"], a["return"], rtol=0.02)
    np.testing.assert_array_equal(b["success"], a["success"])
    assert w.warnings == 0  # no world dropped a contact or a constraint row


@needs_warp
@pytest.mark.slow
def test_warp_randomizes_each_world_like_the_c_engine(engines):
    """sim2real=B draws kp, kd and friction per world at every reset; the Warp worlds get the C engine's values."""
    _, c, w = engines("valve_npg_sim2real_B")
    c.reset(3)
    w.reset(3)
    for name in ("kp", "kd", "friction"):
        np.testing.assert_array_equal(w.physics_parameters[name], c.physics_parameters[name])
        assert np.ptp(w.physics_parameters[name]) > 0.1
    gain = w.wmodel.actuator_gainprm.numpy()[:, w.act_ids, 0]
    np.testing.assert_allclose(gain, c.batch.expanded("actuator_gainprm")[:, c.act_ids, 0], rtol=1e-6)


@needs_warp
@pytest.mark.slow
def test_warp_substep_recording_matches_the_c_engine(engines):
    """The physics-rate joint trace (vibration analysis) comes from the same physics steps on both engines."""
    spec, c, w = engines("valve_npg")
    actions = _actions(spec, c, "gaussian", 1)[:3]
    traces = []
    for task in (c, w):
        task.set_substep_recording(True)
        task.reset(1)
        traces.append([task.step(a).info["joint_angles_substeps"] for a in actions])
        task.set_substep_recording(False)
    np.testing.assert_allclose(np.array(traces[1]), np.array(traces[0]), atol=1e-4)
    assert np.array(traces[1]).shape == (3, N, c.frame_skip, c.action_size)


@needs_warp
def test_make_task_picks_the_engine_from_the_spec():
    from dexspec.compile.sim_task import SimVectorTask
    from dexspec.compile.warp_task import WarpVectorTask
    from dexspec.launch.tasks import make_task

    assert type(make_task(load("valve_npg.yaml"), 2)) is SimVectorTask
    task = make_task(load("valve_npg.yaml", "sim.engine=warp"), 2)
    assert type(task) is WarpVectorTask and task.device == "cpu" and task.num_envs == 2


def _metrics(run) -> list[float]:
    with open(run / "metrics.csv") as f:
        return [float(row["return_mean"]) for row in csv.DictReader(f)]


@needs_warp
@pytest.mark.slow
def test_a_short_valve_training_on_warp_raises_the_return_as_on_the_c_engine(tmp_path):
    """15 TNPG iterations of 60 valve trajectories (36k env steps) on each engine, same spec and seed: the mean
    return of the last 3 iterations beats the first 3 by a wide margin on both (measured: +49 C, +47 Warp, from
    about -125), and the Warp run ends near the C run (the engines' trajectories differ by float32 noise, which
    NPG's sampling noise dwarfs)."""
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train
    from dexspec.schema.loader import load_spec

    small = [
        "algorithm.iterations=15",
        "algorithm.trajectories_per_iter=60",
        "evaluation.rollouts=4",
        "evaluation.every=15",
        "++evaluation.confirm_rollouts=40",
        "++evaluation.stop_when_trained=false",
        "++logging.mcap=false",
        "sim.threads=1",
    ]
    gain = {}
    final = {}
    for engine in ("mujoco", "warp"):
        spec = load_spec(SPECS / "valve_npg.yaml", [*small, f"sim.engine={engine}"], require_demos=False)
        train(spec, tmp_path / engine, make_task, quiet=True)
        returns = _metrics(tmp_path / engine)
        final[engine] = float(np.mean(returns[-3:]))
        gain[engine] = final[engine] - float(np.mean(returns[:3]))
    assert gain["mujoco"] > 20 and gain["warp"] > 20, gain
    assert abs(final["warp"] - final["mujoco"]) < 25, final


runner = CliRunner()


def test_validate_refuses_the_foam_valve_on_warp_naming_the_field():
    result = runner.invoke(app, ["validate", str(SPECS / "foam_valve_npg.yaml"), "sim.engine=warp"])
    assert result.exit_code == 1
    lines = [line for line in result.output.splitlines() if "object.material" in line]
    assert len(lines) == 1 and "warp" in lines[0] and "sim.engine=mujoco" in lines[0], result.output
    assert "Traceback" not in result.output
    ok = runner.invoke(app, ["validate", str(SPECS / "foam_valve_npg.yaml")])
    assert ok.exit_code == 0, ok.output


def test_validate_names_the_extra_when_mujoco_warp_is_missing(monkeypatch):
    monkeypatch.setattr(semantic, "warp_installed", lambda: False)
    result = runner.invoke(app, ["validate", str(SPECS / "valve_npg.yaml"), "sim.engine=warp"])
    assert result.exit_code == 1
    assert "sim.engine" in result.output and "pip install 'dexspec[warp]'" in result.output, result.output
    assert runner.invoke(app, ["validate", str(SPECS / "valve_npg.yaml")]).exit_code == 0


def test_validate_refuses_cuda_on_the_c_engine_and_warp_on_hardware():
    cuda = runner.invoke(app, ["validate", str(SPECS / "valve_npg.yaml"), "sim.device=cuda"])
    assert cuda.exit_code == 1 and "sim.device" in cuda.output and "sim.engine: warp" in cuda.output
    hw = runner.invoke(app, ["validate", str(SPECS / "valve_hw.yaml"), "sim.engine=warp"])
    assert hw.exit_code == 1 and "sim.engine" in hw.output and "hardware" in hw.output


def test_default_engine_fields_leave_the_resolved_spec_and_its_hash_unchanged():
    """Specs that do not name an engine dump as before the fields existed, so old run folders' ``spec_sha256``
    still match (resume, eval); a warp spec records its engine and device."""
    plain = load("valve_npg.yaml").model_dump(mode="json")["sim"]
    assert plain == {"threads": None}
    warp = load("valve_npg.yaml", "sim.engine=warp", "sim.device=cuda").model_dump(mode="json")["sim"]
    assert warp == {"threads": None, "engine": "warp", "device": "cuda"}
