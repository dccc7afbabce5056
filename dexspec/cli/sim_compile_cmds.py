"""`dexspec compile` and `dexspec render`: the compiled model as a file, and headless videos of a task.

Registered by ``sim_cmds.register`` (the simulation command group). Heavy imports (MuJoCo) happen inside the
commands. Exit codes: 0 done, 1 invalid spec or failure (message on stderr), 2 usage error (missing file, options).
"""

from __future__ import annotations

from pathlib import Path

import typer

from dexspec.schema.json_text import dumps as strict_json

COMPILE_HELP = """Compile a spec into its MuJoCo model: write the exact model the task simulates as one loadable MJCF
file (actuators configured for the spec's action mode; no external assets), and/or print its numbers.

\b
Examples:
  dexspec compile specs/door_npg.yaml --mjcf door.xml
  dexspec compile specs/valve_npg.yaml action=torque --mjcf valve_torque.xml --info
  dexspec compile specs/allegro_valve_npg.yaml --info --json
  dexspec compile specs/valve_hw.yaml --mjcf twin.xml   # a hardware spec: its simulated twin (the emulator's)
"""

RENDER_HELP = """Render a headless video (MP4, H.264) of the spec's task driven by the scripted controller, random
actions, or a trained run's deterministic policy (--policy RUN_DIR), one frame per control step. Uses MUJOCO_GL=egl
unless MUJOCO_GL is already set.

With --policy RUN_DIR the spec is the run's own spec.yaml (what it was launched with, overrides included); SPEC can
be left out, and a SPEC that is not the run's spec is rendered only with --other-spec.

\b
Examples:
  dexspec render specs/door_npg.yaml --out door.mp4
  dexspec render specs/valve_npg.yaml --out valve.mp4 --policy random --steps 80 --seed 3
  dexspec render --policy outputs/2026-12-14/18-31-41 --out trained.mp4
  dexspec render specs/valve_npg.yaml sim2real=C --policy outputs/2026-12-14/18-31-41 --other-spec --out c.mp4
"""


def _load_sim_spec(args: list[str], command: str = "compile", twin: bool = False):
    """SPEC [KEY=VALUE...] -> Spec; bad input exits with the spec's problems (1) or a usage error (2).

    ``twin``: a hardware spec becomes its simulated twin, the model the bus emulator (``emulator://mujoco``) steps:
    the same robot and object, the servos' own position control whatever the spec's action mode.
    """
    from dexspec.cli.common import load_spec_or_exit, split_spec_args

    spec = load_spec_or_exit(*split_spec_args(args, command), need_sim=not twin)
    if spec.backend == "hardware":
        typer.echo(
            f"note: '{spec.name}' is a hardware spec; this is its simulated twin, the model the bus emulator"
            " (hardware.port=emulator://mujoco) runs, with position-controlled servos",
            err=True,
        )
        action = spec.action.model_copy(update={"mode": "position"})
        spec = spec.model_copy(update={"backend": "sim", "action": action})
    return spec


def _info_text(data: dict) -> str:
    return (
        f"spec            {data['spec']} ({data['robot']} + {data['object']})\n"
        f"observation     {data['observation_size']}  ({', '.join(data['observation_names'])})\n"
        f"action          {data['action_size']} {data['action_mode']}  ({', '.join(data['action_names'])})\n"
        f"control rate    {data['control_rate_hz']:g} Hz (period {data['control_period_s'] * 1e3:g} ms)\n"
        f"timestep        {data['timestep_s'] * 1e3:g} ms, frame skip {data['frame_skip']}\n"
        f"horizon         {data['horizon']} steps\n"
        f"model           nq={data['nq']} nv={data['nv']} nu={data['nu']} nbody={data['nbody']} ngeom={data['ngeom']}\n"
        f"reward terms    {', '.join(data['reward_terms'])}"
    )


def compile_cmd(
    args: list[str] = typer.Argument(..., metavar="SPEC [KEY=VALUE...]", help="spec file, then overrides"),
    mjcf: str = typer.Option(None, "--mjcf", metavar="OUT.xml", help="write the compiled model here"),
    info: bool = typer.Option(False, "--info", help="print observation/action sizes, rates, timestep, frame skip"),
    as_json: bool = typer.Option(False, "--json", help="print the info as one JSON object"),
) -> None:
    spec = _load_sim_spec(args, twin=True)
    from dexspec.compile.export import ExportError, export_mjcf, task_info

    try:
        data = export_mjcf(spec, mjcf) if mjcf else task_info(spec)
    except (ExportError, OSError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(1) from None
    if as_json:
        typer.echo(strict_json(data, indent=2))
        return
    if mjcf:
        typer.echo(f"wrote {mjcf} (nq={data['nq']} nv={data['nv']} nu={data['nu']} nbody={data['nbody']})")
    if info or not mjcf:
        typer.echo(_info_text(data))


VIDEO_SUFFIXES = (".mp4", ".mkv", ".mov")  # containers ffmpeg writes H.264 into (compile/render.py's encoder)


def render_cmd(
    args: list[str] = typer.Argument(
        None,
        metavar="[SPEC] [KEY=VALUE...]",
        help="spec file, then overrides (with --policy RUN_DIR: default the run's own spec.yaml)",
    ),
    out: str = typer.Option(..., "--out", metavar="FILE.mp4", help="video file to write"),
    policy: str = typer.Option("scripted", "--policy", help="scripted | random | a run folder (its trained policy)"),
    steps: int = typer.Option(None, "--steps", min=1, help="control steps (default: one horizon)"),
    seed: int = typer.Option(None, "--seed", help="episode seed (default: the spec's)"),
    width: int = typer.Option(640, "--width", min=16, help="pixels, a multiple of 16"),
    height: int = typer.Option(480, "--height", min=16, help="pixels, a multiple of 16"),
    camera: str = typer.Option(None, "--camera", help="model camera (default: the object's overview, else front)"),
    other_spec: bool = typer.Option(
        False,
        "--other-spec",
        help="with --policy RUN_DIR: render under SPEC although the policy was trained on another",
    ),
) -> None:
    from dexspec.compile.gl import choose_gl_backend

    choose_gl_backend()
    run_dir = Path(policy)
    if policy not in ("scripted", "random") and not (run_dir / "spec.yaml").is_file():
        typer.echo(f"error: --policy must be 'scripted', 'random' or a run folder, got '{policy}'", err=True)
        raise typer.Exit(2)
    if width % 16 or height % 16:
        typer.echo(f"error: --width and --height must be multiples of 16, got {width}x{height}", err=True)
        raise typer.Exit(2)
    if Path(out).is_dir() or Path(out).suffix.lower() not in VIDEO_SUFFIXES:
        got = "is a folder" if Path(out).is_dir() else f"has the extension '{Path(out).suffix or '(none)'}'"
        typer.echo(f"error: --out {out} {got}; expected a video file ending in {', '.join(VIDEO_SUFFIXES)}", err=True)
        raise typer.Exit(2)
    args = list(args or [])
    trained = policy not in ("scripted", "random")
    if trained:
        args, source = _run_spec_args(run_dir, args, other_spec)
    spec = _load_sim_spec(args, "render")
    from dexspec.compile.render import RenderError, random_policy, render_episode
    from dexspec.demos.generate import scripted_policy
    from dexspec.runtime.run_folder import RunFolderError
    from dexspec.schema.robot_description import joint_names

    try:
        if trained:
            act = _trained_policy(run_dir, spec, other_spec, source)
        elif policy == "scripted":
            try:
                act = scripted_policy(spec)
            except ValueError as err:
                raise ValueError(f"{err} (try --policy random)") from None
        else:
            act = random_policy(len(joint_names(spec)), spec.seed if seed is None else seed)
        result = render_episode(spec, act, out, steps=steps, seed=seed, width=width, height=height, camera=camera)
    except (RenderError, ValueError, RunFolderError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(1) from None
    ok = ", ".join("yes" if s else "no" for s in result.successes)
    typer.echo(
        f"wrote {result.path}: {result.frames} frames at {spec.robot.control_rate:g} fps, "
        f"{result.episodes} episode(s), success: {ok}; {result.seconds_per_frame * 1e3:.1f} ms/frame rendering"
    )


def _run_spec_args(run_dir: Path, args: list[str], other_spec: bool) -> tuple[list[str], str]:
    """The SPEC [KEY=VALUE...] to render a run's policy under, and how to name it in messages.

    A run's policy belongs with the run's own resolved spec.yaml (the spec it was launched from plus its overrides),
    so that is the default: with no SPEC, or with a SPEC that resolves to another spec (typically the file the run
    was launched from, without the run's overrides), unless ``--other-spec`` asks for SPEC on purpose."""
    from dexspec.cli.common import resolve_spec_arg
    from dexspec.schema.overrides import looks_like_override

    own = run_dir / "spec.yaml"
    given = [a for a in args if Path(a).is_file() or not looks_like_override(a)]
    if not given:
        return [str(own), *args], " ".join([str(own), *args])
    if other_spec:
        return args, " ".join(args)
    from dexspec.cli.common import load_spec_or_exit, split_spec_args
    from dexspec.runtime.evaluate import read_spec_file
    from dexspec.runtime.run_folder import RunFolderError, sha256_text, spec_to_yaml

    path, overrides = split_spec_args(args, "render")
    chosen = load_spec_or_exit(resolve_spec_arg(path), overrides)
    try:
        same = sha256_text(spec_to_yaml(chosen)) == sha256_text(spec_to_yaml(read_spec_file(own)))
    except RunFolderError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(1) from None
    if same:
        return args, " ".join(args)
    typer.echo(
        f"note: {' '.join(args)} is not the spec this run trained under; rendering under {own} "
        "(pass --other-spec to render under SPEC)",
        err=True,
    )
    return [str(own)], str(own)


def _trained_policy(run_dir: Path, spec, other_spec: bool, source: str):
    """A run's deterministic policy (the mean action) as an ``act_fn``; the runtime owns the networks.

    SPEC must be the spec the policy was trained with (its checkpoint's spec_sha256) unless ``--other-spec``, and
    the task's sizes must fit the policy: both are one-line errors, never a traceback mid-render.
    """
    import numpy as np
    import torch

    from dexspec.compile.export import task_info
    from dexspec.runtime.evaluate import check_sizes, open_run

    loaded = open_run(run_dir, spec, other_spec, source)
    for note in loaded.notes:
        typer.echo(note.replace("evaluating", "rendering"), err=True)
    info = task_info(spec)
    check_sizes(loaded, info["observation_size"], info["action_size"])
    net = loaded.policy
    return lambda obs, t: net.act(torch.from_numpy(np.asarray(obs, dtype=float)[None]), None, True).numpy()[0]


def register(app: typer.Typer) -> None:
    """Add `compile` and `render` to the app (called from ``sim_cmds.register``)."""
    app.command("compile", help=COMPILE_HELP, no_args_is_help=True)(compile_cmd)
    app.command("render", help=RENDER_HELP, no_args_is_help=True)(render_cmd)
