"""What every command that takes ``SPEC [KEY=VALUE...]`` does the same way: split, load, report, exit.

Exit codes are the CLI's contract: 1 for an invalid spec (each problem as FILE:LINE:COL: field: message), 2 for a
usage error (no such file, wrong arguments, a backend the command cannot serve).
"""

from __future__ import annotations

from pathlib import Path
from typing import NoReturn

import typer


def fail(lines: list[str] | str, code: int = 1) -> NoReturn:
    for line in [lines] if isinstance(lines, str) else lines:
        typer.secho(str(line), err=True, fg=typer.colors.RED)
    raise typer.Exit(code)


def resolve_spec_arg(arg: str) -> str:
    """A SPEC argument as a file: the file if it exists, else the shipped spec of that name (``valve_npg``, from
    an installed wheel or a clone; ``dexspec specs list``), else the argument unchanged (its error comes later)."""
    if Path(arg).exists():
        return arg
    from dexspec.schema.shipped import find_spec

    shipped = find_spec(arg)
    return str(shipped) if shipped is not None else arg


def split_spec_args(args: list[str], command: str) -> tuple[str, list[str]]:
    """One spec file, then Hydra overrides (``KEY=VALUE``, ``+KEY=VALUE``, ``~KEY``)."""
    from dexspec.schema.overrides import looks_like_override

    def is_path(arg: str) -> bool:  # an existing file is a spec even if its name has a '='
        return Path(arg).is_file() or not looks_like_override(arg)

    paths = [a for a in args if is_path(a)]
    overrides = [a for a in args if not is_path(a)]
    if len(paths) != 1:
        fail(
            f"error: expected one spec file, got {len(paths)}: {' '.join(paths) or 'none'} "
            f"(dexspec {command} SPEC [KEY=VALUE...])",
            2,
        )
    return resolve_spec_arg(paths[0]), overrides


def load_spec_or_exit(path: str | Path, overrides: list[str], require_demos: bool = False, need_sim: bool = False):
    """The validated Spec, or the process ends with its problems (no traceback)."""
    from dexspec.launch.jobs import load_jobs
    from dexspec.schema.loader import SpecError

    path = resolve_spec_arg(str(path))
    if not Path(path).exists():
        fail(f"{path}: no such spec file", 2)
    try:
        (job,) = load_jobs(path, overrides, require_demos=require_demos, check_port=False)  # composed once
        spec = job.spec
    except SpecError as error:
        fail([str(e) for e in error.errors], 2 if error.usage else 1)
    if need_sim and spec.backend != "sim":
        fail(f"error: spec '{spec.name}' has backend '{spec.backend}'; this command needs backend=sim", 2)
    return spec
