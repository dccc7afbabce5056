"""Load a spec file (a Hydra primary config) into a validated `Spec`, or report every problem with its position.

Pipeline: parse every file the spec pulls in (syntax errors, duplicate keys) -> compose with Hydra's compose API
(defaults lists, config groups, overrides) -> validate with pydantic -> semantic checks (``semantic.py``). Problems
of one phase are all reported together; positions come from ``provenance.SourceMap``, which is only built when
there is something to report, so a valid spec costs one Hydra compose and one pydantic validation.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from dexspec.schema.compose import (
    ValueAtKeyError,
    compose_spec_dict,
    compose_with_defaults,
    defaults_list,
    key_parts,
)
from dexspec.schema.errors import Problem, SpecError, describe, strip_union_tags
from dexspec.schema.models import SECTION_MEMBERS, Spec
from dexspec.schema.overrides import parse_overrides, split_text
from dexspec.schema.provenance import SourceMap, display_name, node_sources, parse_file

__all__ = ["CheckResult", "Problem", "SpecError", "check_spec", "compose_spec_dict", "load_spec"]


@dataclass
class CheckResult:
    """What `check_spec` found: the spec (None if invalid) and every problem, warnings included."""

    spec: Spec | None
    problems: list[Problem] = field(default_factory=list)
    #: the spec as composed before the overrides were applied (``compose_with_defaults``), when captured
    base: dict | None = None

    @property
    def errors(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "error"]

    @property
    def warnings(self) -> list[Problem]:
        return [p for p in self.problems if p.severity == "warning"]


def load_spec(path: str | Path, overrides: Sequence[str] = (), *, require_demos: bool = True) -> Spec:
    """Compose, validate, and make relative file references (demos) absolute against the spec's folder.

    Raises `SpecError` with every problem found. ``require_demos=False`` turns a missing demo file into a warning
    (demos are generated from the spec, so `dexspec validate` must not insist on them); a demo file that exists
    but does not match the spec is always an error.
    """
    result = check_spec(path, overrides, require_demos=require_demos)
    if result.errors or result.spec is None:
        raise SpecError(result.errors or result.problems, usage=_is_usage(result))
    return result.spec


def check_spec(
    path: str | Path,
    overrides: Sequence[str] = (),
    *,
    require_demos: bool = True,
    model_check: Callable[[Spec], Sequence[Any]] | None = None,
    cache: bool = False,
) -> CheckResult:
    """Like `load_spec` but returns problems (errors and warnings) instead of raising.

    ``model_check(spec) -> [Issue]`` runs last on a spec without errors: the check of the model files the spec names
    (``dexspec.compile.objects.mjcf_check.check``: this package cannot import MuJoCo, so the caller passes it)."""
    path = Path(path)
    name = display_name(path)
    if path.is_dir():
        return CheckResult(
            None, [Problem("is a folder; expected a spec file (.yaml)", file=name, line=0, col=0, severity="usage")]
        )
    if not path.is_file():
        return CheckResult(None, [Problem("no such spec file", file=name, line=0, col=0, severity="usage")])
    if path.suffix != ".yaml":
        return CheckResult(
            None,
            [Problem("spec files must end in .yaml (Hydra config names)", file=name, line=1, col=1, severity="usage")],
        )
    path = path.resolve()
    group_of = _group_file_of(path)
    if group_of:
        return CheckResult(
            None,
            [
                Problem(
                    f"this is an option of the config group '{path.parent.name}', not a spec; check it through a "
                    f"spec that uses the group: "
                    f"dexspec validate {display_name(group_of)} {path.parent.name}={path.stem}",
                    file=name,
                    line=0,
                    col=0,
                )
            ],
        )
    problems = _syntax_problems(path, overrides)
    if problems:
        return CheckResult(None, problems)
    try:
        data, defaults, base = compose_with_defaults(path, overrides, cache=cache)  # cache=True: dexspec validate
    except SpecError as exc:
        found = exc.items + _other_override_problems(path, overrides, exc.items, require_demos)
        order = {text: i for i, text in enumerate(overrides)}  # as typed on the command line
        return CheckResult(None, sorted(found, key=lambda p: order.get(p.override or "", -1)))
    except ValueAtKeyError as exc:
        sources = build_source_map(path, overrides)
        found = getattr(exc, "found", [(exc.loc, exc.message)])  # interpolation.OutsideInterpolationError: several
        return CheckResult(None, _in_file_order([sources.problem(loc, message) for loc, message in found]))
    try:
        spec = Spec.model_validate(data)
    except ValidationError as exc:
        sources = build_source_map(path, overrides, defaults)
        return CheckResult(None, _in_file_order(_validation_problems(exc, data, sources)))
    from dexspec.schema.semantic import check as semantic_check

    issues = semantic_check(spec, path.parent, require_demos=require_demos)
    problems = []
    if issues:
        sources = build_source_map(path, overrides, defaults)
        problems = _in_file_order(
            [sources.problem(i.loc, i.message, at_key=i.at_key, severity=i.severity) for i in issues]
        )
    _absolute_files(spec, path.parent)
    if model_check is not None and not any(p.severity == "error" for p in problems):
        found = model_check(spec)  # the names the spec uses, against the compiled model files
        if found:
            sources = build_source_map(path, overrides, defaults)
            found = [sources.problem(i.loc, i.message, at_key=i.at_key, severity=i.severity) for i in found]
            problems = _in_file_order(problems + found)
    return CheckResult(None if any(p.severity == "error" for p in problems) else spec, problems, base)


def _other_override_problems(
    path: Path, overrides: Sequence[str], found: list[Problem], require_demos: bool
) -> list[Problem]:
    """The problems of the overrides after the one Hydra's composition stopped at (it reports only its first
    failure): the spec is checked again without the overrides already named, once per bad override at most, so a
    command line with several mistakes (``reward=r9 sim2real=Q algorithm.step_size=abc``) is answered in one go.
    Only problems that name an override are kept: the rest describe a spec the user did not ask for."""
    bad = {p.override for p in found if p.override is not None}
    rest = [o for o in overrides if o not in bad]
    if not bad or not rest or len(rest) == len(overrides):
        return []
    seen = {str(p) for p in found}
    result = check_spec(path, rest, require_demos=require_demos)
    return [p for p in result.problems if p.override is not None and p.severity != "warning" and str(p) not in seen]


def _absolute_files(spec: Spec, folder: Path) -> None:
    """The files a spec names (demos, an MJCF object's and robot's file), made absolute against its folder."""
    from dexspec.schema.object_file import resolve

    demos = spec.algorithm.dapg.demos
    if demos and not Path(demos).is_absolute():
        spec.algorithm.dapg.demos = str((folder / demos).resolve())
    if getattr(spec.object, "file", None):  # an MJCF object: its file, relative to the spec's folder
        spec.object.file = str(resolve(folder, spec.object.file))  # type: ignore[union-attr]
    if getattr(spec.robot, "file", None):  # an MJCF robot: its file, relative to the spec's folder
        spec.robot.file = str(resolve(folder, spec.robot.file))  # type: ignore[union-attr]


def _group_file_of(path: Path) -> Path | None:
    """A spec one folder up whose defaults list names ``path``'s folder as a config group (``- reward: ...``),
    i.e. ``path`` is a group option such as specs/reward/r1.yaml rather than a spec."""
    group = path.parent.name
    from dexspec.schema.limits import MAX_FILE_BYTES

    for candidate in sorted(path.parent.parent.glob("*.yaml")):
        try:
            if candidate.stat().st_size > MAX_FILE_BYTES:
                continue  # not a spec (and not worth reading)
            text = candidate.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            continue
        if re.search(rf"^\s*-\s*(override\s+)?{re.escape(group)}(@\S+)?\s*:", text, re.M):
            return candidate
    return None


def _is_usage(result: CheckResult) -> bool:
    return any(p.severity == "usage" for p in result.problems)


# ---------------------------------------------------------------- positions


def _static_files(path: Path, overrides: Sequence[str]) -> list[Path]:
    """The files a spec pulls in, found by reading ``defaults:`` lists directly (before Hydra, so that a YAML
    syntax error is reported at its own position rather than as a Hydra failure)."""
    import yaml

    choices = {}
    for text in overrides:
        _, key, value = split_text(text)
        if value is not None and (path.parent / key).is_dir():
            choices[key] = value
    seen: list[Path] = []
    todo = [path]
    while todo:
        file = todo.pop()
        if file in seen or not file.is_file():
            continue
        seen.append(file)
        node, problems = parse_file(file)
        if problems or not isinstance(node, yaml.MappingNode):
            continue
        for key, value in node.value:
            if key.value != "defaults" or not isinstance(value, yaml.SequenceNode):
                continue
            for item in value.value:
                if isinstance(item, yaml.MappingNode):  # first: after `item.value != "_self_"` pyright sees a str
                    for k, v in item.value:
                        group = str(k.value).removeprefix("override ").strip()
                        option = choices.get(group, getattr(v, "value", None))
                        if isinstance(option, str):
                            todo.append(path.parent / group / f"{option}.yaml")
                elif isinstance(item, yaml.ScalarNode) and item.value != "_self_":
                    todo.append(path.parent / f"{item.value}.yaml")
    return seen


def _syntax_problems(path: Path, overrides: Sequence[str]) -> list[Problem]:
    problems: list[Problem] = []
    for file in _static_files(path, overrides):
        problems.extend(parse_file(file)[1])
    return problems


def build_source_map(path: Path, overrides: Sequence[str] = (), defaults: list[Any] | None = None) -> SourceMap:
    """Positions of every value of the composed spec, from Hydra's own defaults list (the real merge order)."""
    sources = SourceMap(display_name(path))
    if defaults is None:
        defaults = defaults_list(path, overrides)
    for entry in defaults:
        config_path = entry.config_path or ""
        if not config_path or config_path.startswith("hydra/") or entry.parent == "hydra/config":
            continue
        file = path.parent / f"{config_path}.yaml"
        if not file.is_file():
            continue
        node, _ = parse_file(file)
        if node is None:
            continue
        prefix = tuple(p for p in (entry.package or "").split(".") if p)
        sources.apply(node_sources(node, display_name(file), prefix))
    for ov in parse_overrides(overrides):
        if ov.kind in ("delete", "hydra") or (path.parent / ov.name).is_dir():
            continue
        sources.set_override(tuple(key_parts(ov.name)), ov.text)
    return sources


def _validation_problems(exc: ValidationError, data: dict, sources: SourceMap) -> list[Problem]:
    out: list[Problem] = []
    seen: set[tuple[str, str]] = set()
    for err in exc.errors():
        loc = strip_union_tags(tuple(err["loc"]), data)
        # the message keeps the robot/object member (Valve, Box, ...) so it can say which type has the field
        message = describe(dict(err, loc=strip_union_tags(tuple(err["loc"]), data, keep=SECTION_MEMBERS)), Spec)
        problem = sources.problem(loc, message, at_key=err["type"] in ("extra_forbidden", "missing"))
        if (problem.path, problem.where) in seen:
            continue  # one message per field: union members fail together
        seen.add((problem.path, problem.where))
        out.append(problem)
    return out


def _in_file_order(problems: list[Problem]) -> list[Problem]:
    """Sort by file and line (overrides last), as a reader goes through the files; stable otherwise."""
    return sorted(problems, key=lambda p: (p.file is None, p.file or "", p.line or 0, p.col or 0))
