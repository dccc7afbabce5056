"""Hardware commands: `record_command` backs `dexspec demos record` (the runtime's `demos` group wires it).

Kept as a plain function so the `demos` sub-app (dexspec/cli/runtime_cmds.py) owns the command name; importing this
module stays cheap (the serial bus, the emulator and MuJoCo load inside the function).
"""

from __future__ import annotations

from pathlib import Path

import typer


def record_command(
    spec: Path,
    n: int = 20,
    out: Path = Path("demos.mcap"),
    overrides: list[str] | None = None,
    max_steps: int | None = None,
) -> int:
    """Record ``n`` kinesthetic demos of ``spec`` on its robot (or ``hardware.port: emulator``) into ``out``."""
    from dexspec.hardware.bus import BusError
    from dexspec.hardware.record import KeyboardOperator, record_demos
    from dexspec.hardware.safety import SafetyStop
    from dexspec.schema.loader import SpecError, load_spec

    try:
        loaded = load_spec(spec, overrides or [], require_demos=False)
    except SpecError as error:
        typer.secho("\n".join(error.errors), err=True, fg=typer.colors.RED)
        raise typer.Exit(1) from None
    if loaded.hardware is None:
        typer.secho(f"{spec}: demos record needs a 'hardware' section (port, motor_ids)", err=True, fg=typer.colors.RED)
        raise typer.Exit(2)
    try:
        episodes = record_demos(
            loaded, n, out, operator=KeyboardOperator(), max_steps=max_steps or 3 * loaded.algorithm.horizon
        )
    except (BusError, SafetyStop) as error:
        typer.secho(f"recording stopped: {error} (demos recorded so far are in {out})", err=True, fg=typer.colors.RED)
        raise typer.Exit(1) from None
    typer.echo(f"wrote {len(episodes)} demos to {out}")
    return len(episodes)


def register(app: typer.Typer) -> None:
    """Nothing top-level: `dexspec demos record` lives in the runtime's `demos` group and calls `record_command`."""
