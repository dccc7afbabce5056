"""Which OmegaConf interpolations a spec may use: references to its own keys, nothing that reads outside it.

A spec is the whole record of an experiment: the run folder's ``spec.yaml`` is what reproduces it. OmegaConf
resolvers read the world instead: ``${oc.env:HOME}`` an environment variable (written, resolved, into the run
folder: a secret in ``AWS_SECRET_ACCESS_KEY`` would land there), ``${oc.decode:...}`` parses arbitrary text,
``${now:...}`` the clock, ``${hydra:runtime.cwd}`` the caller's folder, and any resolver a plugin registers runs
its own code. So outside ``hydra.*`` (Hydra's own settings: output folders built from ``${now:...}``, never part
of the spec) a spec may interpolate only ``${path.to.key}`` of itself, and the command-line overrides likewise.

The rule is syntactic and exact for OmegaConf's grammar: a node reference (``${a.b}``, ``${..a}``, ``${a[0]}``)
can never hold a ``:`` (its key characters exclude it), while every resolver call is ``${name:...}``, its name
possibly itself an interpolation (``${${x}:y}``). So a ``:`` anywhere inside unescaped ``${...}`` is a resolver.
Hydra resolves two places before the composed spec exists, so they are checked apart: defaults lists
(`defaults_problem`, on every file Hydra loads) and config-group overrides (`override_problems`).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from dexspec.schema.compose import ValueAtKeyError
from dexspec.schema.errors import Problem
from dexspec.schema.overrides import is_hydra_key, split_text

Loc = tuple[str | int, ...]


class OutsideInterpolationError(ValueAtKeyError):
    """Interpolations that read outside the spec; ``found`` holds one (loc, message) per value."""

    def __init__(self, found: list[tuple[Loc, str]]):
        super().__init__(found[0][0], found[0][1])
        self.found = found


def check_interpolations(raw: Any) -> None:
    """Raise `OutsideInterpolationError` for every value of ``raw`` (the composed spec, unresolved:
    ``OmegaConf.to_container(cfg, resolve=False)``) whose interpolation is not a reference within the spec."""
    found = [(loc, message) for loc, message in _scan(raw, ()) if loc[:1] != ("hydra",)]
    if found:
        raise OutsideInterpolationError(found)


def _scan(value: Any, loc: Loc) -> Iterator[tuple[Loc, str]]:
    """Walk with an explicit stack (the composed tree is bounded by limits.py, but recursion is not needed)."""
    todo: list[tuple[Any, Loc]] = [(value, loc)]
    while todo:
        node, where = todo.pop()
        if isinstance(node, dict):
            todo.extend((v, (*where, k)) for k, v in reversed(list(node.items())))
        elif isinstance(node, list):
            todo.extend((v, (*where, i)) for i, v in reversed(list(enumerate(node))))
        elif isinstance(node, str) and "${" in node:
            message = outside_reason(node)
            if message is not None:
                yield where, message


def outside_reason(text: str) -> str | None:
    """One line saying why ``text``'s first interpolation reads outside the spec, or None if it does not."""
    depth, start, i = 0, -1, 0
    while i < len(text):
        char = text[i]
        if char == "\\" and text.startswith("${", i + 1):
            i += 3  # an escaped, literal "${"
            continue
        if text.startswith("${", i):
            if depth == 0:
                start = i
            depth += 1
            i += 2
            continue
        if depth and char == "}":
            depth -= 1
        elif depth and char == ":":
            return _message(text, start, i)
        elif depth and text.startswith("hydra", i) and text[start + 2 : i].strip() == "":
            after = text[i + 5 : i + 6]
            if after in (".", "}", "[", " "):
                return _message(text, start, i, "refers to Hydra's runtime settings (hydra.*), not to the spec")
        i += 1
    return None


def _message(text: str, start: int, colon: int, why: str | None = None) -> str:
    """``interpolation ${oc.env:...} reads outside the spec; write the value``, the name cut short."""
    name = text[start + 2 : colon].strip()
    shown = f"${{{name}:...}}" if why is None else _clip(text[start:])
    reason = why or "reads outside the spec"
    return f"interpolation {shown} {reason}; write the value (a spec may only refer to its own keys, ${{path.to.key}})"


def _clip(text: str, limit: int = 40) -> str:
    end = text.find("}")
    piece = text[: end + 1] if 0 <= end < limit else text[:limit] + "..."
    return piece


def defaults_problem(file: Path, name: str) -> Problem | None:
    """A resolver in ``file``'s defaults list (``- override reward: ${oc.env:RW}``): Hydra resolves those while it
    composes, so the environment would pick a config group's option; the first one, at its entry, or None."""
    import yaml

    from dexspec.schema.provenance import parse_file

    node, _ = parse_file(file)
    if not isinstance(node, yaml.MappingNode):
        return None
    for key, value in node.value:
        if key.value != "defaults" or not isinstance(value, yaml.SequenceNode):
            continue
        for i, item in enumerate(value.value):
            texts = [item] if isinstance(item, yaml.ScalarNode) else []
            if isinstance(item, yaml.MappingNode):
                texts = [n for pair in item.value for n in pair if isinstance(n, yaml.ScalarNode)]
            for text in texts:
                message = outside_reason(str(text.value))
                if message is not None:
                    mark = text.start_mark
                    return Problem(message, path=f"defaults[{i}]", file=name, line=mark.line + 1, col=mark.column + 1)
    return None


def override_problems(overrides: Sequence[str], config_dir: Path) -> list[Problem]:
    """Resolvers in overrides Hydra resolves before the composed spec exists: a config group's choice
    (``reward=${oc.env:RW}``, ``+extra/x@y=...``). Overrides of values are found in the composed spec, at their key;
    Hydra's own settings (``hydra.*``, ``hydra/...``) are left to Hydra."""
    problems = []
    for text in overrides:
        _, key, value = split_text(text)
        if value is None or is_hydra_key(key):
            continue
        if "/" in key or "@" in key or (config_dir / key).is_dir():
            message = outside_reason(value)
            if message is not None:
                problems.append(Problem(message, path=key, override=text))
    return problems
