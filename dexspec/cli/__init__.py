"""The `dexspec` command line. Each command group lives in its own module and registers itself here.

Heavy imports (torch, MuJoCo) happen inside the commands that need them, so `dexspec validate` stays fast.
"""

from __future__ import annotations

import typer

from dexspec.cli import analysis_cmds, run_cmds, runtime_cmds, sim_cmds, spec_cmds

app = typer.Typer(
    name="dexspec",
    help="Dexterous-manipulation RL experiments as YAML specs: validate, compile, train, compare.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

for module in (spec_cmds, sim_cmds, run_cmds, runtime_cmds, analysis_cmds):
    module.register(app)


def main() -> None:
    app()
