"""Every example in `--help` works as printed: its options exist, and its spec and overrides validate.

The examples are the first thing a user copies; a stale one (an option that was renamed, an override the schema
no longer takes, Hydra's ``+`` on a field that needs none) is caught here instead of by them.
"""

from __future__ import annotations

import glob
import shlex
from collections.abc import Iterator
from pathlib import Path

import pytest
import typer
from conftest import REPO, SPECS

from dexspec.cli import app
from dexspec.launch.hydra_app import expand_jobs, validate_jobs
from dexspec.schema import Spec
from dexspec.schema.overrides import parse_overrides

#: Commands whose SPEC is a spec file (the others take run folders, sweeps or nothing).
SPEC_COMMANDS = {"validate", "show", "bench", "compile", "render", "run", "demos generate", "demos record"}


def commands() -> Iterator[tuple[str, object]]:
    def walk(command, path: list[str]):
        if path:
            yield " ".join(path), command
        for name, sub in (getattr(command, "commands", None) or {}).items():
            yield from walk(sub, [*path, name])

    yield from walk(typer.main.get_command(app), [])


def examples(command) -> list[str]:
    """The ``dexspec ...`` lines of a command's help, comments and shell redirections cut off."""
    text = f"{command.help or ''}\n{command.epilog or ''}"
    found = []
    for line in text.splitlines():
        line = line.strip().removeprefix("Example:").removeprefix("Examples:").strip()
        if line.startswith("dexspec "):
            found.append(line.split("  #")[0].split(" # ")[0].strip())
    return found


def all_examples() -> list[tuple[str, str]]:
    return [(name, line) for name, command in commands() for line in examples(command)]


def _args(line: str, name: str) -> list[str]:
    """The arguments after ``dexspec NAME``, up to a shell operator (``>``, ``&&``, ``|``)."""
    words = shlex.split(line)[1:]
    for stop in (">", "&&", "|"):
        words = words[: words.index(stop)] if stop in words else words
    assert words[: len(name.split())] == name.split(), line
    return words[len(name.split()) :]


def _positionals(command, args: list[str]) -> list[str]:
    """The arguments that are neither an option nor an option's value."""
    takes_value = {o for p in command.params if not getattr(p, "is_flag", False) for o in getattr(p, "opts", [])}
    out, skip = [], False
    for arg in args:
        if skip:
            skip = False
        elif arg.startswith("-") and "=" not in arg:
            skip = arg in takes_value
        elif not arg.startswith("--"):
            out.append(arg)
    return out


def _field(key: str) -> bool:
    """True if the dotted key is a field of the spec schema (set with plain KEY=VALUE, no Hydra ``+``)."""
    model: object = Spec
    for part in key.split("."):
        fields = getattr(model, "model_fields", None)
        if not fields or part not in fields:
            return False
        annotation = fields[part].annotation
        model = next((a for a in getattr(annotation, "__args__", ()) if hasattr(a, "model_fields")), annotation)
    return True


def _probe(overrides: list[str]) -> list[str]:
    """An optuna search's interval()/range() as a choice of its two bounds, so the basic expansion can check it."""
    out = []
    for override, text in zip((o.parsed for o in parse_overrides(overrides)), overrides, strict=True):
        value = override.value()
        if override.is_sweep_override() and not override.is_discrete_sweep() and hasattr(value, "start"):
            out.append(f"{override.get_key_element()}={value.start},{value.end}")
        else:
            out.append(text)
    return out


def check_spec_example(command, name: str, line: str) -> None:
    args = _args(line, name)
    words = _positionals(command, args)
    specs = [w for w in words if w.endswith(".yaml") and "outputs/" not in w and not w.startswith("my")]
    overrides = [w for w in words if "=" in w or w.startswith("~")]
    multirun = "-m" in args or "--multirun" in args
    if name == "bench" and "--engine" in args:  # bench --engine warp validates the spec with sim.engine=warp
        overrides.append(f"sim.engine={args[args.index('--engine') + 1]}")
    for spec in specs:
        paths = sorted(glob.glob(str(REPO / spec))) if "*" in spec else [str(REPO / spec)]
        assert paths and all(Path(p).is_file() for p in paths), f"{line}: no such spec {spec}"
        jobs = expand_jobs(_probe(overrides), multirun)
        for path in paths:
            validate_jobs(Path(path), jobs, require_demos=False)
    needless = [o for o in overrides if o.startswith("+") and not o.startswith("++") and _field(o[1:].split("=")[0])]
    assert not needless, f"{line}: '+' is for keys outside the schema; a field is set with plain KEY=VALUE"


@pytest.mark.parametrize(("name", "line"), all_examples(), ids=lambda v: v if " " not in v else None)
def test_help_example_parses_and_its_spec_validates(name: str, line: str) -> None:
    command = dict(commands())[name]
    command.make_context(f"dexspec {name}", _args(line, name), resilient_parsing=False)
    if name in SPEC_COMMANDS:
        check_spec_example(command, name, line)


@pytest.mark.parametrize("name", sorted(SPEC_COMMANDS))
def test_override_examples_in_argument_help_validate(name: str) -> None:
    """``reward=r1 algorithm.step_size=0.05 ...`` in an argument's help is an example too."""
    command = dict(commands())[name]
    for param in command.params:
        words = [w for w in (getattr(param, "help", None) or "").split() if "=" in w and not w.endswith(":")]
        overrides = [w.rstrip(",") for w in words if not w.startswith("-") and not w.split("=")[0].isupper()]
        if overrides:
            check_spec_example(command, name, f"dexspec {name} specs/valve_npg.yaml {' '.join(overrides)} -m")


def test_examples_were_found() -> None:
    assert len(all_examples()) > 30
    assert str(SPECS).endswith("specs")
