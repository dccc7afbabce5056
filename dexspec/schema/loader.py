"""Load a spec file (a Hydra primary config) into a validated `Spec`, or report every problem with its position.

Pipeline: parse every file the spec pulls in (syntax errors, duplicate keys) -> compose with Hydra's compose API
(defaults lists, config groups, overrides) -> validate with pydantic -> semantic checks (``semantic.py``). Problems
of one phase are all reported together; positions come from ``provenance.SourceMap``, which is only built when
there is something to report, so a valid spec costs one Hydra compose and one pydantic validation.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from .errors import Problem, SpecError, describe, strip_union_tags, suggest, unknown_field_message
from .models import Spec
from .provenance import SourceMap, display_name, node_sources, parse_file

__all__ = ["CheckResult", "Problem", "SpecError", "check_spec", "compose_spec_dict", "load_spec"]


@dataclass
class CheckResult:
    """What `check_spec` found: the spec (None if invalid) and every problem, warnings included."""

    spec: Spec | None
    problems: list[Problem] = field(default_factory=list)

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


def check_spec(path: str | Path, overrides: Sequence[str] = (), *, require_demos: bool = True) -> CheckResult:
    """Like `load_spec` but returns problems (errors and warnings) instead of raising."""
    path = Path(path)
    name = display_name(path)
    if not path.is_file():
        return CheckResult(None, [Problem("no such spec file", file=name, line=0, col=0, severity="usage")])
    if path.suffix != ".yaml":
        return CheckResult(None, [Problem("spec files must end in .yaml (Hydra config names)", file=name,
                                          line=1, col=1, severity="usage")])
    path = path.resolve()
    problems = _syntax_problems(path, overrides)
    if problems:
        return CheckResult(None, problems)
    try:
        data, defaults = _compose(path, overrides)
    except SpecError as exc:
        return CheckResult(None, exc.items)
    try:
        spec = Spec.model_validate(data)
    except ValidationError as exc:
        sources = build_source_map(path, overrides, defaults)
        return CheckResult(None, _in_file_order(_validation_problems(exc, data, sources)))
    from .semantic import check as semantic_check

    issues = semantic_check(spec, path.parent, require_demos=require_demos)
    problems = []
    if issues:
        sources = build_source_map(path, overrides, defaults)
        problems = _in_file_order(
            [sources.problem(i.loc, i.message, at_key=i.at_key, severity=i.severity) for i in issues]
        )
    demos = spec.algorithm.dapg.demos
    if demos and not Path(demos).is_absolute():
        spec.algorithm.dapg.demos = str((path.parent / demos).resolve())
    return CheckResult(None if any(p.severity == "error" for p in problems) else spec, problems)


def _is_usage(result: CheckResult) -> bool:
    return any(p.severity == "usage" for p in result.problems)


# ---------------------------------------------------------------- composition


def _hydra_dir(path: Path):  # type: ignore[no-untyped-def]
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    return initialize_config_dir(config_dir=str(path.parent), version_base=None)


def compose_spec_dict(path: str | Path, overrides: Sequence[str] = ()) -> dict:
    """Resolve the spec's Hydra defaults and the overrides into one plain dict.

    Raises `SpecError` naming the bad override (``reward=r9``, ``algorithm.stepsize=0.1``) or the defaults entry.
    """
    return _compose(Path(path), overrides)[0]


def _compose(path: Path, overrides: Sequence[str]) -> tuple[dict, list[Any] | None]:
    """`compose_spec_dict`, plus the defaults list Hydra merged (its ``ResultDefault`` entries, in merge order),
    captured from the same composition so positions cost no second pass (None if this Hydra hides it)."""
    from hydra import compose
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    path = path.resolve()
    parsed = _parse_overrides(overrides)
    try:
        with warnings.catch_warnings(), _hydra_dir(path):
            warnings.simplefilter("ignore")  # Hydra's upgrade notes (missing _self_, ...) are not spec errors
            captured = _capture_defaults(GlobalHydra.instance().config_loader())
            cfg = compose(config_name=path.stem, overrides=list(overrides))
        data = OmegaConf.to_container(cfg, resolve=True)
    except (HydraException, OmegaConfBaseException) as exc:
        raise SpecError(_compose_problems(exc, path, parsed)) from None
    except Exception as exc:  # noqa: BLE001 - Hydra raises plain ValueErrors etc. for malformed defaults lists
        raise SpecError(_compose_problems(exc, path, parsed)) from None
    finally:
        GlobalHydra.instance().clear()
    if not isinstance(data, dict):
        raise SpecError([Problem("the spec must be a mapping of fields", file=display_name(path), line=1, col=1)])
    data.pop("hydra", None)
    return data, (captured[-1] if captured else None)


def _capture_defaults(loader: Any) -> list[list[Any]]:
    """Record the defaults list the loader merges (Hydra 1.3 ``_compose_config_from_defaults_list``); the patch
    lives on this loader instance only, which is discarded with the GlobalHydra it belongs to."""
    captured: list[list[Any]] = []
    original = getattr(loader, "_compose_config_from_defaults_list", None)
    if original is None:
        return captured

    def recording(defaults: list[Any], repo: Any) -> Any:
        captured.append(list(defaults))
        return original(defaults=defaults, repo=repo)

    loader._compose_config_from_defaults_list = recording
    return captured


def _parse_overrides(overrides: Sequence[str]) -> list[Any]:
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    parser = OverridesParser.create()
    out, problems = [], []
    for text in overrides:
        try:
            out.extend(parser.parse_overrides([text]))
        except HydraException as exc:
            first = str(exc).splitlines()[1:2] or [str(exc)]
            problems.append(Problem(f"not a KEY=VALUE override ({first[0].strip()})", override=text))
    if problems:
        raise SpecError(problems)
    return out


def _group_options(config_dir: Path, group: str) -> list[str]:
    folder = config_dir / group
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def _compose_problems(exc: Exception, path: Path, parsed: list[Any]) -> list[Problem]:
    """Turn a Hydra composition error into problems at the override or the defaults entry responsible."""
    text = str(exc)
    config_dir = path.parent
    missing = re.search(r"In '([^']+)': Could not (?:find|load) '([^']+)'", text) or re.search(
        r"Could not (?:find|load) '([^']+)'", text
    )
    if missing:
        parent, target = (missing.group(1), missing.group(2)) if missing.lastindex == 2 else (path.stem,
                                                                                             missing.group(1))
        group, _, option = target.rpartition("/")
        options = _group_options(config_dir, group) if group else sorted(p.stem for p in config_dir.glob("*.yaml"))
        what = f"no option '{option}' in config group '{group}'" if group else f"no spec named '{option}'"
        message = f"{what}{suggest(option, options)} (available: {', '.join(options) or 'none'})"
        for ov in parsed:
            if ov.key_or_group == group and str(ov.value()) == option:
                return [Problem(message, path=group, override=ov.input_line)]
        return [_defaults_problem(config_dir / f"{parent}.yaml", group, option, message)]
    could_not = re.search(r"Could not (?:override|append to config)[^']*'([^']+)'", text)
    if could_not:
        key = could_not.group(1)
        for ov in parsed:
            if ov.key_or_group != key:
                continue
            value = ov.input_line.split("=", 1)[-1]
            if ov.is_add():
                msg = f"'{key}' is already set; drop the '+' to change it"
            elif (config_dir / key).is_dir():
                options = ", ".join(_group_options(config_dir, key))
                msg = (f"config group '{key}' is not in this spec's defaults list; add it with +{key}={value} "
                       f"(options: {options})")
            elif _known_path(tuple(_key_parts(key))):
                msg = f"this spec does not set '{key}' yet; add it with a leading '+': +{key}={value}"
            else:
                msg = unknown_field_message(Spec, _first_unknown(tuple(_key_parts(key))))
            return [Problem(msg, path=key, override=ov.input_line)]
    first = next((line for line in text.splitlines() if line.strip()), type(exc).__name__)
    in_file = re.search(r"In '([^']+)'", text)
    file = config_dir / f"{in_file.group(1)}.yaml" if in_file else path
    if "defaults" in text.lower() or isinstance(exc, ValueError | TypeError):
        return [_defaults_problem(file if file.is_file() else path, "", "\0",
                                  f"cannot compose the spec: {first}; expected a list of spec names, "
                                  "{group: option} entries and _self_")]
    return [Problem(f"cannot compose the spec: {first}", file=display_name(path), line=1, col=1)]


def _defaults_problem(file: Path, group: str, option: str, message: str) -> Problem:
    """Place a problem on the ``defaults:`` entry of ``file`` that names ``group`` (or, without a group, the
    spec ``option``); on the ``defaults`` key itself when no entry matches."""
    import yaml

    name = display_name(file)
    node, _ = parse_file(file) if file.is_file() else (None, [])
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            if key.value != "defaults":
                continue
            for i, item in enumerate(value.value if isinstance(value, yaml.SequenceNode) else []):
                if _entry_matches(item, group, option):
                    m = item.start_mark
                    return Problem(message, path=f"defaults[{i}]", file=name, line=m.line + 1, col=m.column + 1)
            return Problem(message, path="defaults", file=name, line=key.start_mark.line + 1,
                           col=key.start_mark.column + 1)
    return Problem(message, path="defaults", file=name, line=1, col=1)


def _entry_matches(item: Any, group: str, option: str) -> bool:
    import yaml

    if isinstance(item, yaml.ScalarNode):
        return not group and str(item.value) == option
    if isinstance(item, yaml.MappingNode) and group:
        keys = [str(k.value).removeprefix("override ").strip().split("@")[0] for k, _ in item.value]
        return group in keys
    return False


# ---------------------------------------------------------------- positions


def _static_files(path: Path, overrides: Sequence[str]) -> list[Path]:
    """The files a spec pulls in, found by reading ``defaults:`` lists directly (before Hydra, so that a YAML
    syntax error is reported at its own position rather than as a Hydra failure)."""
    import yaml

    choices = {}
    for text in overrides:
        key, eq, value = text.partition("=")
        if eq and (path.parent / key.lstrip("+~")).is_dir():
            choices[key.lstrip("+~")] = value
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
                if isinstance(item, yaml.ScalarNode) and item.value != "_self_":
                    todo.append(path.parent / f"{item.value}.yaml")
                elif isinstance(item, yaml.MappingNode):
                    for k, v in item.value:
                        group = str(k.value).removeprefix("override ").strip()
                        option = choices.get(group, getattr(v, "value", None))
                        if isinstance(option, str):
                            todo.append(path.parent / group / f"{option}.yaml")
    return seen


def _syntax_problems(path: Path, overrides: Sequence[str]) -> list[Problem]:
    problems: list[Problem] = []
    for file in _static_files(path, overrides):
        problems.extend(parse_file(file)[1])
    return problems


def _defaults_list(path: Path, overrides: Sequence[str]) -> list[Any]:
    """Hydra's defaults list computed on its own (when it could not be captured from the composition)."""
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import RunMode

    try:
        with warnings.catch_warnings(), _hydra_dir(path):
            warnings.simplefilter("ignore")
            loader = GlobalHydra.instance().config_loader()
            return list(loader.compute_defaults_list(path.stem, list(overrides), RunMode.RUN).defaults)
    except Exception:  # noqa: BLE001 - positions are best effort; compose already succeeded
        return []
    finally:
        GlobalHydra.instance().clear()


def build_source_map(path: Path, overrides: Sequence[str] = (), defaults: list[Any] | None = None) -> SourceMap:
    """Positions of every value of the composed spec, from Hydra's own defaults list (the real merge order)."""
    sources = SourceMap(display_name(path))
    if defaults is None:
        defaults = _defaults_list(path, overrides)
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
    for ov in _parse_overrides(overrides):
        if ov.is_delete() or (path.parent / ov.key_or_group).is_dir() or ov.key_or_group.startswith("hydra"):
            continue
        sources.set_override(tuple(_key_parts(ov.key_or_group)), ov.input_line)
    return sources


def _known_path(loc: tuple[str | int, ...]) -> bool:
    """Whether ``loc`` names a field of the schema (any key below a free-form mapping such as joint_limits)."""
    return len(_first_unknown(loc)) > len(loc)


def _first_unknown(loc: tuple[str | int, ...]) -> tuple[str | int, ...]:
    """``loc`` cut after its first part that is not a field (all of ``loc`` plus a sentinel if every part is)."""
    import typing

    from .errors import _unwrap

    tp: Any = Spec
    for i, part in enumerate(loc):
        tp = _unwrap(tp)
        origin = typing.get_origin(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            if str(part) not in tp.model_fields:
                return loc[: i + 1]
            tp = tp.model_fields[str(part)].annotation
        elif origin is dict:
            tp = typing.get_args(tp)[1]
        elif origin is list:
            tp = typing.get_args(tp)[0]
        else:
            return loc[: i + 1]
    return loc + ("",)


def _key_parts(key: str) -> list[str | int]:
    return [int(p) if p.isdigit() else p for p in key.split(".")]


def _validation_problems(exc: ValidationError, data: dict, sources: SourceMap) -> list[Problem]:
    out: list[Problem] = []
    seen: set[tuple[str, str]] = set()
    for err in exc.errors():
        loc = strip_union_tags(tuple(err["loc"]), data)
        err = dict(err, loc=loc)
        problem = sources.problem(loc, describe(err, Spec), at_key=err["type"] in ("extra_forbidden", "missing"))
        if (problem.path, problem.where) in seen:
            continue  # one message per field: union members fail together
        seen.add((problem.path, problem.where))
        out.append(problem)
    return out



def _in_file_order(problems: list[Problem]) -> list[Problem]:
    """Sort by file and line (overrides last), as a reader goes through the files; stable otherwise."""
    return sorted(problems, key=lambda p: (p.file is None, p.file or "", p.line or 0, p.col or 0))
