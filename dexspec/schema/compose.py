"""Hydra composition of a spec, and Hydra's errors turned into problems at the override or defaults entry.

Uses Hydra's public compose API; the one private hook (capturing the defaults list Hydra merged, for positions) is
optional and falls back to Hydra's ``compute_defaults_list``.
"""

from __future__ import annotations

import contextlib
import re
import typing
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from dexspec.schema import compose_cache
from dexspec.schema.errors import (
    Problem,
    SpecError,
    suggest,
    tagged_members,
    unknown_field_message,
    unwrap_type,
)
from dexspec.schema.limits import InputLimitError
from dexspec.schema.models import Spec
from dexspec.schema.overrides import Override, is_hydra_key, parse_overrides, quote_urls, split_text
from dexspec.schema.provenance import display_name, parse_file


@contextlib.contextmanager
def _hydra_dir(path: Path) -> Iterator[None]:
    """Hydra initialized on the spec's folder for the duration of the block; whatever Hydra state the caller had
    (a running Hydra app, its version_base) is put back afterwards, so load_spec is safe to call from inside one."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.initialize import get_gh_backup, restore_gh_from_backup
    from hydra.version import VersionBase

    backup = get_gh_backup()
    base = VersionBase.instance().getbase()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(path.parent), version_base=None):
            yield
    finally:
        restore_gh_from_backup(backup)
        VersionBase.instance().version_base = base


def compose_spec_dict(path: str | Path, overrides: Sequence[str] = ()) -> dict:
    """Resolve the spec's Hydra defaults and the overrides into one plain dict.

    Raises `SpecError` naming the bad override (``reward=r9``, ``algorithm.stepsize=0.1``) or the defaults entry.
    """
    return compose_with_defaults(Path(path), overrides)[0]


def compose_with_defaults(
    path: Path, overrides: Sequence[str], *, cache: bool = False
) -> tuple[dict, list[Any] | None, dict | None]:
    """`compose_spec_dict`, plus the defaults list Hydra merged (its ``ResultDefault`` entries, in merge order) and
    the spec as merged before the overrides were applied (unresolved, ``hydra`` left out), both captured from the
    same composition so positions and `hydra_form`'s choice of ``++`` cost no second pass (None if this Hydra hides
    them).

    ``cache=True`` (`dexspec validate`): a composition of the same inputs done before comes from the user cache
    (``compose_cache.py``) without importing Hydra, with None for the defaults list and the base."""
    cache_key = compose_cache.key(path.resolve(), overrides) if cache else None
    cached = compose_cache.load(cache_key) if cache_key else None
    if cached is not None:
        return cached, None, None
    from hydra import compose
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf import OmegaConf
    from omegaconf.errors import InterpolationResolutionError, OmegaConfBaseException

    path = path.resolve()
    parsed = parse_overrides(overrides)
    from dexspec.schema.interpolation import override_problems

    if found := override_problems(overrides, path.parent):  # a group choice Hydra would resolve (${oc.env:...})
        raise SpecError(found)
    try:
        with warnings.catch_warnings(), _hydra_dir(path):
            warnings.simplefilter("ignore")  # Hydra's upgrade notes (missing _self_, ...) are not spec errors
            captured, bases = _capture_defaults(GlobalHydra.instance().config_loader())
            _bound_file_sources(GlobalHydra.instance().config_loader())
            cfg = compose(config_name=path.stem, overrides=hydra_form(overrides, path.parent))
        from dexspec.schema.interpolation import check_interpolations

        check_interpolations(OmegaConf.to_container(cfg, resolve=False))  # before anything resolves (oc.env)
        try:
            data = OmegaConf.to_container(cfg, resolve=True)
        except InterpolationResolutionError as exc:
            key = str(getattr(exc, "full_key", "") or "")
            msg = str(getattr(exc, "msg", "") or exc).splitlines()[0]
            raise ValueAtKeyError(tuple(key_parts(key)), f"cannot resolve the interpolation: {msg}") from None
    except ValueAtKeyError:
        raise
    except (HydraException, OmegaConfBaseException, InputLimitError) as exc:
        raise SpecError(_limit_problems(exc) or _compose_problems(exc, path, parsed)) from None
    except RecursionError:  # limits.py bounds nesting; the last line of defence (a deep override value)
        raise SpecError([Problem("nested too deeply to compose", file=display_name(path), line=1, col=1)]) from None
    except Exception as exc:  # noqa: BLE001 - Hydra raises plain ValueErrors etc. for malformed defaults lists
        raise SpecError(_limit_problems(exc) or _compose_problems(exc, path, parsed)) from None
    if not isinstance(data, dict):
        raise SpecError([Problem("the spec must be a mapping of fields", file=display_name(path), line=1, col=1)])
    data.pop("hydra", None)
    if cache_key:
        compose_cache.store(cache_key, data)
    return data, (captured[-1] if captured else None), (bases[-1] if bases else None)


def _bound_file_sources(loader: Any) -> None:
    """Check every file Hydra loads from the spec's folder against ``limits.py`` before OmegaConf expands it, and
    the values of all of them together: the loader parsed only the files it could find statically, Hydra may load
    more (a group file's own defaults, a long defaults chain). The wrapper lives on this loader's source
    instances, discarded with their GlobalHydra."""
    from dexspec.schema.limits import MAX_TOTAL_NODES, file_limits

    repository = getattr(loader, "repository", None)
    counted: dict[Path, int] = {}
    for source in repository.get_sources() if repository is not None else []:
        if source.scheme() != "file" or not hasattr(source, "load_config"):
            continue
        original = source.load_config

        def load_config(config_path: str, _original: Any = original, _root: str = source.path) -> Any:
            name = config_path if config_path.endswith(".yaml") else f"{config_path}.yaml"
            file = Path(_root) / name
            problem, values = file_limits(file, display_name(file))
            counted[file] = values
            if problem is None:  # a resolver in a defaults list: Hydra would resolve it while composing
                from dexspec.schema.interpolation import defaults_problem

                problem = defaults_problem(file, display_name(file))
            if problem is None and sum(counted.values()) > MAX_TOTAL_NODES:
                problem = Problem(
                    f"the spec and the {len(counted)} files it composes hold more than {MAX_TOTAL_NODES} keys and "
                    f"values; expected at most {MAX_TOTAL_NODES}",
                    file=display_name(file),
                    line=0,
                )
            if problem is not None:
                raise InputLimitError(problem)
            return _original(config_path)

        source.load_config = load_config


def _limit_problems(exc: BaseException) -> list[Problem]:
    """The limits problem a config source raised, however Hydra wrapped it (``__cause__``/``__context__``)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, InputLimitError):
            return [current.problem]
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return []


class ValueAtKeyError(Exception):
    """Composition failed at one value (an unresolvable ``${...}``); the loader places it at the value's line."""

    def __init__(self, loc: tuple[str | int, ...], message: str):
        super().__init__(message)
        self.loc, self.message = loc, message


def _capture_defaults(loader: Any) -> tuple[list[list[Any]], list[dict]]:
    """Record the defaults list the loader merges (Hydra 1.3 ``_compose_config_from_defaults_list``) and what the
    merge gave before Hydra applies the overrides to it (a plain copy: Hydra then edits the config in place); the
    patch lives on this loader instance only, which is discarded with the GlobalHydra it belongs to."""
    from omegaconf import OmegaConf

    captured: list[list[Any]] = []
    bases: list[dict] = []
    original = getattr(loader, "_compose_config_from_defaults_list", None)
    if original is None:
        return captured, bases

    def recording(defaults: list[Any], repo: Any) -> Any:
        captured.append(list(defaults))
        cfg = original(defaults=defaults, repo=repo)
        base = OmegaConf.to_container(cfg, resolve=False)
        if isinstance(base, dict):
            base.pop("hydra", None)
            bases.append(base)
        return cfg

    loader._compose_config_from_defaults_list = recording
    return captured, bases


def hydra_form(overrides: Sequence[str], config_dir: Path, composed: dict | None = None) -> list[str]:
    """The overrides as Hydra must see them for the spec language's rule: a field the schema defines can be set as
    is, whether or not the spec's YAML spells it out (``evaluation.stop_when_trained=false``).

    Hydra refuses a plain ``KEY=VALUE`` whose key is absent from the composed YAML; that is Hydra's bookkeeping, not
    the schema's, so a plain override whose every part is a schema field becomes ``++KEY=VALUE`` (set or add).
    Config groups, Hydra's own keys, ``+``/``++``/``~`` overrides and keys below free-form mappings (a new
    ``robot.joint_limits`` entry, a new reward term) are left to Hydra, so unknown keys still fail with their
    "did you mean" hint. URL values are quoted (`quote_urls`). With ``composed`` (the spec composed without
    overrides) only keys absent from it get the ``++``, so Hydra's records (``.hydra/overrides.yaml``) keep the
    user's spelling wherever Hydra accepts it.
    """
    out = []
    for text in quote_urls(overrides):
        prefix, key, value = split_text(text)
        if (
            value is not None
            and not prefix
            and not is_hydra_key(key)
            and "@" not in key
            and "/" not in key
            and not (config_dir / key).is_dir()
            and _is_field_path(tuple(key_parts(key)))
            and not (composed is not None and _present(composed, key.split(".")))
        ):
            text = f"++{text}"
        out.append(text)
    return out


def _present(data: Any, parts: list[str]) -> bool:
    for part in parts:
        if not isinstance(data, dict) or part not in data:
            return False
        data = data[part]
    return True


def _is_field_path(loc: tuple[str | int, ...]) -> bool:
    """Whether every part of ``loc`` is a declared field of a schema model (no free-form mapping key, no index)."""
    tp: Any = Spec
    for part in loc:
        tp = _model_holding(tp, part)
        if not (isinstance(tp, type) and issubclass(tp, BaseModel)) or str(part) not in tp.model_fields:
            return False
        tp = tp.model_fields[str(part)].annotation
    return bool(loc)


def _model_holding(tp: Any, part: str | int) -> Any:
    """``tp`` unwrapped; for a section chosen by ``type`` (robot, object), the member that has the field ``part``."""
    members = tagged_members(tp)
    owner = next((m for m in (members or {}).values() if str(part) in m.model_fields), None)
    return owner if owner is not None else unwrap_type(tp)


def _group_options(config_dir: Path, group: str) -> list[str]:
    folder = config_dir / group
    return sorted(p.stem for p in folder.glob("*.yaml")) if folder.is_dir() else []


def _compose_problems(exc: Exception, path: Path, parsed: list[Override]) -> list[Problem]:
    """Turn a Hydra composition error into problems at the override or the defaults entry responsible."""
    text = str(exc)
    config_dir = path.parent
    missing = re.search(r"In '([^']+)': Could not (?:find|load) '([^']+)'", text) or re.search(
        r"Could not (?:find|load) '([^']+)'", text
    )
    if missing:
        parent, target = (
            (missing.group(1), missing.group(2)) if missing.lastindex == 2 else (path.stem, missing.group(1))
        )
        group, _, option = target.rpartition("/")
        options = _group_options(config_dir, group) if group else sorted(p.stem for p in config_dir.glob("*.yaml"))
        what = f"no option '{option}' in config group '{group}'" if group else f"no spec named '{option}'"
        message = f"{what}{suggest(option, options)} (available: {', '.join(options) or 'none'})"
        for ov in parsed:
            if ov.name == group and str(ov.parsed.value()) == option:
                return [Problem(message, path=group, override=ov.text)]
        return [_defaults_problem(config_dir / f"{parent}.yaml", group, option, message)]
    could_not = re.search(r"Could not (?:override|append to config)[^']*'([^']+)'", text)
    if could_not:
        key = could_not.group(1)
        for ov in parsed:
            if ov.name != key:
                continue
            value = ov.value or ""
            if ov.prefix == "+":
                msg = f"'{key}' is already set; drop the '+' to change it"
            elif (config_dir / key).is_dir():
                options = ", ".join(_group_options(config_dir, key))
                msg = (
                    f"config group '{key}' is not in this spec's defaults list; add it with +{key}={value} "
                    f"(options: {options})"
                )
            elif _known_path(tuple(key_parts(key))):
                msg = f"this spec does not set '{key}' yet; add it with a leading '+': +{key}={value}"
            else:
                msg = unknown_field_message(Spec, _first_unknown(tuple(key_parts(key))))
            return [Problem(msg, path=key, override=ov.text)]
    first = next((line for line in text.splitlines() if line.strip()), type(exc).__name__)
    in_file = re.search(r"In '([^']+)'", text)
    file = config_dir / f"{in_file.group(1)}.yaml" if in_file else path
    if "defaults" in text.lower() or isinstance(exc, ValueError | TypeError):
        return [
            _defaults_problem(
                file if file.is_file() else path,
                "",
                "\0",
                f"cannot compose the spec: {first}; expected a list of spec names, "
                "{group: option} entries and _self_",
            )
        ]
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
            return Problem(
                message, path="defaults", file=name, line=key.start_mark.line + 1, col=key.start_mark.column + 1
            )
    return Problem(message, path="defaults", file=name, line=1, col=1)


def _entry_matches(item: Any, group: str, option: str) -> bool:
    import yaml

    if isinstance(item, yaml.ScalarNode):
        return not group and str(item.value) == option
    if isinstance(item, yaml.MappingNode) and group:
        keys = [str(k.value).removeprefix("override ").strip().split("@")[0] for k, _ in item.value]
        return group in keys
    return False


def defaults_list(path: Path, overrides: Sequence[str]) -> list[Any]:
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


def _known_path(loc: tuple[str | int, ...]) -> bool:
    """Whether ``loc`` names a field of the schema (any key below a free-form mapping such as joint_limits)."""
    return len(_first_unknown(loc)) > len(loc)


def _first_unknown(loc: tuple[str | int, ...]) -> tuple[str | int, ...]:
    """``loc`` cut after its first part that is not a field (all of ``loc`` plus a sentinel if every part is)."""
    tp: Any = Spec
    for i, part in enumerate(loc):
        tp = _model_holding(tp, part)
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


def key_parts(key: str) -> list[str | int]:
    return [int(p) if p.isdigit() else p for p in key.split(".")]
