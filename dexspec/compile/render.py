"""Headless videos of a spec's task: ``render_episode(spec, act_fn, out_path, steps, seed)``.

The episode runs in the composer environment (the same terms and physics as the batched task, one simulation whose
``MjData`` a ``mujoco.Renderer`` can draw), one frame after every control step, so a video of N steps has N frames
at the control rate. Shadows and reflections are off (measured 40-75 ms a 640x480 frame with Mesa's llvmpipe
software renderer on a loaded 2-core machine; a GPU EGL context should be several times faster). Rendering needs an
OpenGL backend: on a headless machine ``MUJOCO_GL=egl`` must be set before MuJoCo is first imported (the CLI does).
Videos are encoded with imageio-ffmpeg's bundled ffmpeg (H.264, yuv420p, plays everywhere).

``act_fn(observation, t) -> action`` receives the flat observation of one environment (the batched task's layout)
and the step index within the current episode, and returns a normalized action; past the horizon a new episode
starts (its seed drawn from ``seed``) and ``t`` restarts at 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ActFn = Callable[[np.ndarray, int], np.ndarray]


class RenderError(RuntimeError):
    """Rendering or encoding is unavailable (no OpenGL context, no encoder); the message says what to do."""


@dataclass
class RenderResult:
    path: Path
    frames: int
    episodes: int
    successes: list[bool]  # the spec's success criterion, per finished (or cut) episode
    seconds_per_frame: float  # rendering only, without physics and encoding


def random_policy(action_size: int, seed: int) -> ActFn:
    """Uniform random normalized actions."""
    rng = np.random.default_rng(seed)
    return lambda obs, t: rng.uniform(-1.0, 1.0, size=action_size)


def _writer(out_path: Path, width: int, height: int, fps: float):
    try:
        import imageio_ffmpeg
    except ImportError as err:  # pragma: no cover - depends on the installation
        raise RenderError("no video encoder: pip install imageio-ffmpeg (bundles ffmpeg)") from err
    writer = imageio_ffmpeg.write_frames(
        str(out_path),
        (width, height),
        fps=fps,  # pyright: ignore[reportArgumentType]  (a float: 12.5Hz; inferred int from its default, 16)
        codec="libx264",
        pix_fmt_out="yuv420p",
        macro_block_size=16,
        output_params=["-crf", "23"],
        ffmpeg_log_level="error",
    )
    writer.send(None)  # start the generator (spawns ffmpeg)
    return writer


def _renderer(model, width: int, height: int):
    import mujoco

    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # mujoco raises plain Exceptions for GL failures
        raise RenderError(
            f"cannot create an OpenGL context ({err}); on a headless machine run with MUJOCO_GL=egl"
        ) from err
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
    return renderer


def default_camera(model) -> str:
    """The object's ``overview`` camera if the model has one, else the arena's ``front`` camera."""
    names = {model.camera(i).name for i in range(model.ncam)}
    return "object/overview" if "object/overview" in names else "front"


def render_episode(
    spec,
    act_fn: ActFn,
    out_path: str | Path,
    steps: int | None = None,
    seed: int | None = None,
    width: int = 640,
    height: int = 480,
    camera: str | None = None,
) -> RenderResult:
    """Run ``act_fn`` for ``steps`` control steps (default: one horizon) and write the video to ``out_path``.

    ``camera``: a camera of the model; by default the object's ``overview`` camera if it has one, else ``front``.
    """
    import time

    from dexspec.compile.composer_env import build_env

    if width % 16 or height % 16:
        raise ValueError(f"width and height must be multiples of 16 (H.264 blocks), got {width}x{height}")
    steps = spec.algorithm.horizon if steps is None else int(steps)
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    seed = spec.seed if seed is None else int(seed)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)

    env = build_env(spec, seed=seed)
    task = env.task
    task.start_next_episode(seed)
    ts = env.reset()  # the first reset compiles the physics; take it only now
    physics = env.physics
    assert physics is not None, "env.reset() compiled the physics"
    renderer = _renderer(physics.model.ptr, width, height)
    camera = camera or default_camera(physics.model.ptr)
    rng = np.random.default_rng(seed)
    fps = float(spec.robot.control_rate)
    writer = _writer(out_path, width, height, fps)
    successes: list[bool] = []
    render_s, frames, episodes = 0.0, 0, 1
    try:
        t = 0
        for _ in range(steps):
            action = np.asarray(act_fn(task.observation_vector(ts.observation), t), dtype=float)
            ts = env.step(action)
            t += 1
            start = time.perf_counter()
            renderer.update_scene(physics.data.ptr, camera=camera)
            frame = renderer.render()
            render_s += time.perf_counter() - start
            writer.send(np.ascontiguousarray(frame))
            frames += 1
            if ts.last() and frames < steps:
                successes.append(task.episode_success())
                task.start_next_episode(int(rng.integers(2**31 - 1)))
                ts = env.reset()
                t = 0
                episodes += 1
        successes.append(task.episode_success())
    finally:
        writer.close()
        renderer.close()
        env.close()
    return RenderResult(out_path, frames, episodes, successes, render_s / max(frames, 1))
