"""`dexspec validate`, `dexspec show`, `dexspec schema`: the spec language on the command line.

These commands import only the schema (pydantic, PyYAML, Hydra's compose API), never torch or MuJoCo, so
`validate` answers in about a second and can run in editors, pre-commit hooks and CI.
Exit codes: 0 valid, 1 invalid spec, 2 usage error (missing file, bad option).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from dexspec.schema.json_text import dumps as strict_json

if TYPE_CHECKING:
    from dexspec.schema import Spec

VALIDATE_HELP = """Check spec files: syntax, types, units, term names, and the semantic rules (observations a
reward needs, demos, joint ranges, hardware bus). Every problem is reported as FILE:LINE:COL: field.path: message.

Arguments after the spec files that contain '=' are Hydra overrides applied to every spec.

\b
Examples:
  dexspec validate specs/*.yaml
  dexspec validate specs/valve_npg.yaml reward=r3 algorithm.step_size=0.05
  dexspec validate --json specs/valve_dapg.yaml
  dexspec validate --strict specs/valve_dapg.yaml     # missing demo files are errors too
"""

SHOW_HELP = """Print the fully resolved spec (defaults lists, config groups and overrides applied, every default
filled in) as YAML with canonical units.

\b
Examples:
  dexspec show specs/valve_npg.yaml
  dexspec show specs/valve_npg.yaml reward=r3 sim2real=C
  dexspec show specs/door_npg.yaml --json
  dexspec show specs/valve_npg.yaml --overrides      # what KEY=VALUE / GROUP=OPTION can change
"""

SCHEMA_HELP = """Print the JSON Schema of a spec (for editors' YAML language servers and other tools).

\b
Examples:
  dexspec schema > dexspec.schema.json              # composed specs (what `show` prints)
  dexspec schema --editor > dexspec.schema.json     # spec files: defaults lists allowed, nothing required
  dexspec schema --editor --section reward          # config-group files such as specs/reward/r1.yaml
"""


def _split(args: list[str]) -> tuple[list[str], list[str]]:
    """Spec paths and KEY=VALUE overrides, in the order given."""
    from dexspec.cli.common import resolve_spec_arg
    from dexspec.schema.overrides import looks_like_override

    specs = [resolve_spec_arg(a) for a in args if not looks_like_override(a)]
    overrides = [a for a in args if looks_like_override(a)]
    return specs, overrides


def _err(text: str) -> None:
    typer.echo(text, err=True)


def validate(
    args: list[str] = typer.Argument(..., metavar="SPEC... [KEY=VALUE...]", help="spec files, then overrides"),
    as_json: bool = typer.Option(False, "--json", help="one JSON object on stdout: per spec, valid + problems"),
    strict: bool = typer.Option(False, "--strict", help="treat warnings (a missing demo file) as errors"),
    hardware: bool = typer.Option(False, "--hardware", help="also run the hardware preflight (bus, ids, limits)"),
) -> None:
    from dexspec.schema.loader import check_spec

    specs, overrides = _split(args)
    if not specs:
        _err("error: no spec file given (dexspec validate SPEC... [KEY=VALUE...])")
        raise typer.Exit(2)
    report, any_invalid, any_usage = [], False, False
    for spec_path in specs:
        result = check_spec(spec_path, overrides, require_demos=strict, model_check=model_check, cache=True)
        problems = list(result.problems)
        usage = any(p.severity == "usage" for p in problems)
        errors = [p for p in problems if p.severity != "warning" or strict]
        if hardware and result.spec is not None and not errors:
            problems += _preflight(result.spec, spec_path)
            errors = [p for p in problems if p.severity != "warning" or strict]
        any_usage |= usage
        any_invalid |= bool(errors) and not usage
        entry = {"spec": spec_path, "valid": not errors, "problems": [p.to_dict() for p in problems]}
        if hardware and result.spec is not None:
            entry["robot_time_estimate_s"] = _robot_time(result.spec)
        report.append(entry)
        if not as_json:
            for p in problems:
                _err(str(p))
            if not errors:
                typer.echo(f"ok  {spec_path}")
            elif not usage:
                typer.echo(f"FAIL {spec_path} ({len(errors)} error{'s' if len(errors) != 1 else ''})")
            if entry.get("robot_time_estimate_s") is not None and result.spec is not None:
                from dexspec.hardware.driver.preflight import describe_robot_time

                typer.echo(f"    {describe_robot_time(result.spec)}")
    if as_json:
        typer.echo(strict_json({"valid": not (any_invalid or any_usage), "specs": report}, indent=2))
    if any_usage:
        raise typer.Exit(2)
    if any_invalid:
        raise typer.Exit(1)


def model_check(spec: Spec) -> list:
    """An MJCF robot's and object's files compiled and the names the spec uses checked (imported only for such a
    spec)."""
    found: list = []
    if spec.robot.type == "mjcf":
        from dexspec.compile.robots.mjcf_check import check as check_robot

        found.extend(check_robot(spec))
    if spec.object.type == "mjcf":
        from dexspec.compile.objects.mjcf_check import check

        found.extend(check(spec))
    return found


def _robot_time(spec: Spec) -> float:
    """The robot time a run of this spec costs on hardware (training, evaluation and resets), seconds."""
    from dexspec.hardware.driver.preflight import estimate_robot_time_s

    return float(estimate_robot_time_s(spec))


def _preflight(spec: Spec, spec_path: str) -> list:
    """`dexspec.hardware.driver.preflight.run_preflight(spec) -> list[str]` as problems of the spec file."""
    from dexspec.hardware.driver.preflight import run_preflight
    from dexspec.schema.errors import Problem

    try:
        found = run_preflight(spec)
    except Exception as exc:  # noqa: BLE001 - a failing preflight is a finding, not a crash
        found = [f"preflight failed: {type(exc).__name__}: {exc}"]
    return [Problem(f"hardware preflight: {msg}", file=spec_path, line=1, col=1) for msg in found]


def show(
    args: list[str] = typer.Argument(..., metavar="SPEC [KEY=VALUE...]", help="one spec file, then overrides"),
    as_json: bool = typer.Option(False, "--json", help="JSON (SI units: radians, seconds, hertz) instead of YAML"),
    overridable: bool = typer.Option(
        False,
        "--overrides",
        help="list the config groups and their options, and every field with its type, unit, default and current value",
    ),
) -> None:
    from dexspec.launch.jobs import load_jobs
    from dexspec.schema.errors import SpecError
    from dexspec.schema.render import spec_yaml

    specs, overrides = _split(args)
    if len(specs) != 1:
        _err(f"error: expected one spec file, got {len(specs)} (dexspec show SPEC [KEY=VALUE...])")
        raise typer.Exit(2)
    try:
        (job,) = load_jobs(specs[0], overrides, require_demos=False, check_port=False)  # as `dexspec run` loads
        spec = job.spec
    except SpecError as exc:
        for line in exc.errors:
            _err(line)
        raise typer.Exit(2 if exc.usage else 1) from None
    if overridable:
        from dexspec.schema import overridable as ov

        groups, rows = ov.config_groups(Path(specs[0]), overrides), ov.field_rows(spec)
        typer.echo(
            strict_json(ov.as_dict(groups, rows), indent=2) if as_json else ov.render_text(groups, rows), nl=as_json
        )
    elif as_json:
        shown = {"format_version": spec.format_version, **spec.model_dump(mode="json")}  # first, as in the YAML
        typer.echo(strict_json(shown, indent=2))
    else:
        typer.echo(spec_yaml(spec), nl=False)


def schema(
    editor: bool = typer.Option(False, "--editor", help="for spec files: allow `defaults:`, require nothing"),
    section: str = typer.Option(None, "--section", help="one top-level field, e.g. reward, action"),
    out: Path = typer.Option(None, "--out", "-o", help="write to this file instead of stdout"),
) -> None:
    from dexspec.schema.json_schema import spec_json_schema

    try:
        data = spec_json_schema(editor=editor, section=section)
    except KeyError:
        from dexspec.schema.models import Spec

        _err(f"error: unknown section '{section}' (expected one of: {', '.join(Spec.model_fields)})")
        raise typer.Exit(2) from None
    text = strict_json(data, indent=2) + "\n"
    if out is None:
        sys.stdout.write(text)
    else:
        out.write_text(text)
        typer.echo(f"wrote {out}")


def register(app: typer.Typer) -> None:
    """Add this module's commands to the app."""
    app.command("validate", help=VALIDATE_HELP, no_args_is_help=True)(validate)
    app.command("show", help=SHOW_HELP, no_args_is_help=True)(show)
    app.command("schema", help=SCHEMA_HELP)(schema)
