"""`dexspec render` / ``render_episode``: a playable video with one frame per control step, headless (EGL).

Rendering runs in subprocesses: the OpenGL backend is fixed when MuJoCo is first imported, and the test process has
imported it without MUJOCO_GL. Skipped where no EGL context can be made.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import SPECS

ENV = {**os.environ, "MUJOCO_GL": "egl"}
PROBE = "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); mujoco.Renderer(m, 16, 16).render()"


def _egl_available() -> bool:
    probe = subprocess.run([sys.executable, "-c", PROBE], env=ENV, capture_output=True, timeout=60)
    return probe.returncode == 0


pytest.importorskip("imageio_ffmpeg", reason="rendering needs imageio-ffmpeg (pip install imageio imageio-ffmpeg)")
pytestmark = pytest.mark.skipif(not _egl_available(), reason="no EGL OpenGL context on this machine")


def _frames(path: Path) -> tuple[int, tuple[int, int], float, float]:
    import imageio

    reader = imageio.get_reader(str(path))
    meta = reader.get_meta_data()
    frames = [reader.get_data(i) for i in range(reader.count_frames())]
    reader.close()
    spread = float(max(f.std() for f in frames))
    change = float(abs(frames[-1].astype(float) - frames[0].astype(float)).mean())
    return len(frames), tuple(meta["size"]), spread, change


def _dexspec(*args: str) -> subprocess.CompletedProcess:
    code = "import sys; from dexspec.cli import main; sys.argv = ['dexspec', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], env=ENV, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_render_cli_writes_a_video_of_the_right_frame_count(tmp_path: Path):
    out = tmp_path / "door.mp4"
    result = _dexspec(
        "render", str(SPECS / "door_npg.yaml"), "--out", str(out), "--steps", "30", "--width", "160", "--height", "128"
    )
    assert result.returncode == 0, result.stderr
    assert "30 frames" in result.stdout
    n, size, spread, change = _frames(out)
    assert n == 30 and size == (160, 128)
    assert spread > 5  # not a blank image
    assert change > 0.5  # the arm moved between the first and last frame


@pytest.mark.slow
def test_random_policy_over_two_episodes(tmp_path: Path):
    out = tmp_path / "valve.mp4"
    result = _dexspec(
        "render",
        str(SPECS / "valve_npg.yaml"),
        "algorithm.horizon=6",
        "--out",
        str(out),
        "--policy",
        "random",
        "--steps",
        "10",
        "--width",
        "96",
        "--height",
        "96",
    )
    assert result.returncode == 0, result.stderr
    assert "2 episode(s)" in result.stdout
    assert _frames(out)[0] == 10


@pytest.mark.slow
def test_render_episode_takes_a_policy_callable(tmp_path: Path):
    out = tmp_path / "policy.mp4"
    code = f"""
import numpy as np
from dexspec.schema.loader import load_spec
from dexspec.compile.render import render_episode
spec = load_spec({str(SPECS / "box_npg.yaml")!r}, require_demos=False)
calls = []
def act(obs, t):
    calls.append((obs.shape, t))
    return np.full(9, np.sin(t))
r = render_episode(spec, act, {str(out)!r}, steps=8, seed=2, width=64, height=64)
assert r.frames == 8 and len(calls) == 8 and calls[0] == ((20,), 0), (r, calls)
print("ok", r.seconds_per_frame)
"""
    result = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert _frames(out)[0] == 8


@pytest.mark.slow
def test_bad_options_are_usage_errors(tmp_path: Path):
    result = _dexspec("render", str(SPECS / "door_npg.yaml"), "--out", str(tmp_path / "x.mp4"), "--policy", "smart")
    assert result.returncode == 2 and "--policy" in result.stderr
    result = _dexspec("render", str(SPECS / "door_npg.yaml"), "--out", str(tmp_path / "x.mp4"), "--width", "100")
    assert result.returncode == 2 and "multiples of 16" in result.stderr


@pytest.mark.slow
def test_gym_env_renders_rgb_arrays():
    code = f"""
from dexspec.schema.loader import load_spec
from dexspec.compile import gym_env
env = gym_env(load_spec({str(SPECS / "door_npg.yaml")!r}), render_mode="rgb_array")
env.reset(seed=0)
frame = env.render()
assert frame.shape == (240, 320, 3) and frame.std() > 5, (frame.shape, frame.std())
env.close()
print("ok")
"""
    result = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr


@pytest.mark.slow
def test_render_cli_plays_a_trained_run(tmp_path):
    """`--policy RUN_DIR`: the run's deterministic policy drives the composer environment of its own spec."""
    from dexspec.launch.tasks import make_task
    from dexspec.runtime.trainer import train
    from dexspec.schema.loader import load_spec

    spec = load_spec(
        SPECS / "valve_npg.yaml",
        ["algorithm.iterations=1", "algorithm.trajectories_per_iter=4", "algorithm.horizon=5", "evaluation.rollouts=1"],
    )
    run = tmp_path / "run"
    train(spec, run, make_task, quiet=True)
    out = tmp_path / "trained.mp4"
    result = _dexspec(
        "render", str(run / "spec.yaml"), "--policy", str(run), "--out", str(out), "--width", "160", "--height", "128"
    )
    assert result.returncode == 0, result.stderr
    assert "5 frames" in result.stdout
    n, size, _, _ = _frames(out)
    assert n == 5 and size == (160, 128)
    bad = _dexspec("render", str(run / "spec.yaml"), "--policy", str(tmp_path), "--out", str(out))
    assert bad.returncode == 2 and "run folder" in bad.stderr
