"""What a spec lets you override: its config groups with their options, and every schema field with its type, unit,
default and current value (``dexspec show SPEC --overrides``), and the term names the spec may use, built in or
from an installed plugin.

Everything here is derived from the schema (``models.py``) and the spec's folder, so a new field or a new group
option shows up without touching this module. Fields below a free-form mapping are listed once with a placeholder
(``reward.<term>.weight``) and their current value per key; list items as ``[]``; ranges (``[low, high]``) are one
field, since that is how they are written and overridden.
"""

from __future__ import annotations

import typing
from collections.abc import Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from dexspec.schema.errors import unwrap_type
from dexspec.schema.models import Range, Spec
from dexspec.schema.overrides import is_hydra_key
from dexspec.schema.units import format_angle, format_frequency, parse_angle, parse_duration, parse_frequency

#: Placeholder names of free-form mapping keys, by the field that holds the mapping.
_KEY_NAMES = {"reward": "<term>", "joint_limits": "<joint>", "params": "<param>"}
#: Units of plain numbers whose unit is a convention rather than a parsed quantity.
_UNITS = {
    "robot.gains.kp": "N m/rad",
    "robot.gains.kd": "N m s/rad",
    "hardware.safety.max_velocity": "rad/s",
    "hardware.safety.max_current_ma": "mA",
    "hardware.safety.max_temperature_c": "degC",
    "hardware.baud": "bit/s",
    "observation.noise": "fraction of range",
    "action.noise": "fraction of range",
    "algorithm.horizon": "control steps",
    "randomization.action_latency": "control steps",
    "success.min_fraction": "fraction of steps",
}
_NO_NAME = object()
_QUANTITIES = {parse_angle: ("angle", "rad (or deg)"), parse_duration: ("duration", "s (or ms)")}
_QUANTITIES[parse_frequency] = ("frequency", "Hz")


@dataclass
class FieldRow:
    path: str
    type: str
    unit: str
    default: str
    current: str
    description: str


@dataclass
class GroupRow:
    group: str
    options: list[str]
    current: str | None


def config_groups(path: Path, overrides: Sequence[str] = ()) -> list[GroupRow]:
    """The config groups next to the spec (folders of ``.yaml`` options) and the option the spec composes."""
    from dexspec.schema.compose import defaults_list

    path = Path(path).resolve()
    chosen: dict[str, str] = {}
    for entry in defaults_list(path, overrides):
        group, _, option = (getattr(entry, "config_path", "") or "").rpartition("/")
        if group and not is_hydra_key(group):
            chosen[group] = option
    rows = []
    for folder in sorted(p for p in path.parent.iterdir() if p.is_dir()):
        options = sorted(p.stem for p in folder.glob("*.yaml"))
        if options:
            rows.append(GroupRow(folder.name, options, chosen.get(folder.name)))
    rows.append(GroupRow("hydra/launcher", launchers(), "basic"))
    return rows


def launchers() -> list[str]:
    """``hydra/launcher=`` options of ``dexspec run -m``: Hydra's own, the installed plugins', dexspec's presets."""
    import importlib.util

    names = {"basic"}
    plugins = {"hydra_plugins.hydra_joblib_launcher": ["joblib"]}
    plugins["hydra_plugins.hydra_submitit_launcher"] = ["submitit_local", "submitit_slurm"]
    for module, options in plugins.items():
        try:
            found = importlib.util.find_spec(module) is not None
        except ImportError:
            found = False
        if found:
            names.update(options)
    presets = Path(__file__).resolve().parents[1] / "conf" / "hydra" / "launcher"
    names.update(p.stem for p in presets.glob("*.yaml"))
    return sorted(names)


def field_rows(spec: Spec | None = None) -> list[FieldRow]:
    """One row per schema field (depth first, schema order); ``current`` from ``spec`` when given."""
    return list(_walk(Spec, "", [spec] if spec is not None else None))


def _walk(
    model: type[BaseModel], prefix: str, values: list[Any] | None, skip: frozenset[str] = frozenset()
) -> Iterator[FieldRow]:
    """``values``: the instances of ``model`` at this place in the spec (several below a mapping), None: no spec."""
    for name, info in model.model_fields.items():
        if name in skip:
            continue
        path = f"{prefix}{name}"
        here = None if values is None else [getattr(v, name) for v in values if v is not None]
        members = _union_models(info.annotation)
        if members:
            yield from _union_rows(path, info, members, here)
            continue
        tp = _plain(info.annotation)
        inner = _model_of(tp)
        if inner is not None and not issubclass(inner, Range):
            yield from _walk(inner, f"{path}.", here)
            continue
        origin = typing.get_origin(tp)
        item_model = _model_of(typing.get_args(tp)[1]) if origin is dict else None
        if item_model is not None:
            key = _KEY_NAMES.get(name, "<name>")
            yield FieldRow(path, f"mapping {key} -> {item_model.__name__}", "", _default(info), _keys(here), _doc(info))
            items = None if here is None else [v for mapping in here for v in mapping.values()]
            yield from _walk(item_model, f"{path}.{key}.", items) if not issubclass(item_model, Range) else iter(())
            continue
        item_model = _model_of(typing.get_args(tp)[0]) if origin is list else None
        if item_model is not None:
            yield FieldRow(path, f"list[{item_model.__name__}]", "", _default(info), _current(here, info), _doc(info))
            items = None if here is None else [v for seq in here for v in seq]
            yield from _walk(item_model, f"{path}[].", items)
            continue
        kind, unit = _kind(info)
        yield FieldRow(path, kind, _UNITS.get(path, unit), _default(info), _current(here, info), _doc(info))


def _union_models(tp: Any) -> list[type[BaseModel]]:
    """The members of a section chosen by its ``type`` (``robot``, ``object``: one model per type), else []."""
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    if not (typing.get_origin(tp) is typing.Union or "UnionType" in str(type(tp))):
        return []
    members = []
    for arg in typing.get_args(tp):
        while typing.get_origin(arg) is typing.Annotated:
            arg = typing.get_args(arg)[0]
        if arg is type(None):
            continue
        if not (isinstance(arg, type) and issubclass(arg, BaseModel)) or "type" not in arg.model_fields:
            return []
        members.append(arg)
    return members if len(members) > 1 else []


def _union_rows(
    path: str, info: FieldInfo, members: list[type[BaseModel]], here: list[Any] | None
) -> Iterator[FieldRow]:
    """``PATH.type`` (one of the members' types), then the fields of the spec's type (the default's without a
    spec): those are the ones a KEY=VALUE can set without changing the type."""
    default = info.get_default(call_default_factory=True)
    chosen = here[0] if here else default
    from dexspec.schema.catalog import PLUGIN_OBJECTS

    # a Literal type per member; the plugin objects' model (``type: str``) stands for the installed plugins' types
    literals = [typing.get_args(m.model_fields["type"].annotation) for m in members]
    kinds = [str(n) for args in literals for n in (args[:1] if args else PLUGIN_OBJECTS)]
    type_info = type(chosen).model_fields["type"]
    current = "" if here is None else "; ".join(dict.fromkeys(str(v.type) for v in here))
    doc = f"{type_info.description or 'the type'}; the rows below are {chosen.type}'s"
    yield FieldRow(f"{path}.type", "one of: " + "|".join(kinds), "", str(default.type), current, doc)
    yield from _walk(type(chosen), f"{path}.", here, skip=frozenset({"type"}))


def _plain(tp: Any) -> Any:
    """Annotated/Optional stripped (the type a value of the field has when set)."""
    return unwrap_type(tp, keep_ambiguous=True)


def _model_of(tp: Any) -> type[BaseModel] | None:
    tp = _plain(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _kind(info: FieldInfo) -> tuple[str, str]:
    """The field's type as a reader writes it (``angle``, ``float > 0``, ``position | velocity``) and its unit."""
    tp = info.annotation
    metadata = list(info.metadata)
    while typing.get_origin(tp) is typing.Annotated:
        args = typing.get_args(tp)
        tp, metadata = args[0], [*args[1:], *metadata]
    for meta in metadata:
        func = getattr(meta, "func", None)
        quantity = _QUANTITIES.get(func) if func is not None else None
        if quantity:
            return quantity
    optional = typing.get_origin(tp) in (typing.Union,) or "UnionType" in str(type(tp))
    text = _type_text(_plain(tp))
    bounds = []
    for meta in metadata:
        for attr, sign in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if getattr(meta, attr, None) is not None:
                bounds.append(f"{sign} {getattr(meta, attr)}")
        for inner in getattr(meta, "metadata", []) or []:  # Field(...) inside Annotated
            for attr, sign in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
                if getattr(inner, attr, None) is not None:
                    bounds.append(f"{sign} {getattr(inner, attr)}")
    text = f"{text} {', '.join(dict.fromkeys(bounds))}" if bounds else text
    unit = ""
    model = _model_of(tp)
    if model is not None and issubclass(model, Range):
        low = model.model_fields["low"]
        sub_kind, unit = _kind(low)
        text = f"[low, high] of {sub_kind}"
    return (f"{text} or null" if optional else text), unit


def _type_text(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is typing.Literal:
        return "one of: " + "|".join(str(a) for a in typing.get_args(tp))
    if origin is list:
        return f"list[{_type_text(_plain(typing.get_args(tp)[0]))}]"
    if origin is dict:
        return f"mapping[str, {_type_text(_plain(typing.get_args(tp)[1]))}]"
    if origin is typing.Union or "UnionType" in str(type(tp)):
        return " | ".join(_type_text(a) for a in typing.get_args(tp))
    return getattr(tp, "__name__", str(tp))


def _default(info: FieldInfo) -> str:
    if info.is_required():
        return "(required)"
    value = info.get_default(call_default_factory=True)
    return _format(value, info)


def _current(values: list[Any] | None, info: FieldInfo) -> str:
    if values is None:
        return ""
    if not values:
        return "(unset)"
    shown = list(dict.fromkeys(_format(v, info) for v in values))
    return shown[0] if len(shown) == 1 else "; ".join(shown)


def _keys(values: list[Any] | None) -> str:
    if values is None:
        return ""
    return ", ".join(k for mapping in values for k in mapping) or "(empty)"


def _format(value: Any, info: FieldInfo) -> str:
    funcs = {getattr(m, "func", None) for m in info.metadata}
    if isinstance(value, float) and parse_angle in funcs:
        return format_angle(value)
    if isinstance(value, float) and parse_frequency in funcs:
        return format_frequency(value)
    if isinstance(value, Range):
        low = {getattr(m, "func", None) for m in type(value).model_fields["low"].metadata}
        fmt = format_angle if parse_angle in low else None
        return f"[{_num(value.low, fmt)}, {_num(value.high, fmt)}]"
    if isinstance(value, BaseModel):
        name = getattr(value, "name", _NO_NAME)  # a named section (a term) reads as its name
        if name is not _NO_NAME:
            return str(name)
        return _flow({k: v for k, v in value.model_dump().items() if v is not None})
    if isinstance(value, list):
        return "[" + ", ".join(_format(v, info) if isinstance(v, BaseModel) else _flow(v) for v in value) + "]"
    return _flow(value)


def _flow(value: Any) -> str:
    """A plain value as YAML flow style (``{kp: null, kd: 2.0}``, ``[1, 2]``, ``true``), never a Python repr."""
    if isinstance(value, BaseModel):
        value = value.model_dump()
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    return "null" if value is None else str(value)


def _num(value: float, fmt: Any) -> str:
    return fmt(value) if fmt else f"{value:g}"


def _doc(info: FieldInfo) -> str:
    return info.description or ""


@dataclass
class TermRow:
    field: str  # where the name goes: observation.terms, reward.<term>.term, success.signal
    name: str
    package: str  # dexspec (built in) or the installed plugin declaring it
    params: dict[str, str]  # param -> kind (angle, float, int, joint, site, body)
    doc: str


def term_rows() -> list[TermRow]:
    """Every term name a spec can use here: the built-in ones, then those of installed plugins (their package)."""
    from dexspec.schema import catalog

    kinds = (
        ("observation.terms", catalog.OBSERVATION_TERMS),
        ("reward.<term>.term", catalog.REWARD_TERMS),
        ("success.signal", catalog.SUCCESS_SIGNALS),
    )
    return [TermRow(f, n, i.package, dict(i.params), i.doc) for f, terms in kinds for n, i in terms.items()]


def as_dict(groups: list[GroupRow], rows: list[FieldRow]) -> dict[str, Any]:
    """The JSON form of `--overrides --json`."""
    from dexspec.schema.catalog import ASSET_PLUGINS, PLUGINS

    return {
        "groups": [asdict(g) for g in groups],
        "fields": [asdict(r) for r in rows],
        "terms": [asdict(t) for t in term_rows()],
        "plugin_problems": [*PLUGINS.problems, *ASSET_PLUGINS.problems],
    }


def render_terms() -> list[str]:
    """The term names by where they go, each marked with its package, then the plugins' object types; refused
    plugins last, one line each."""
    from dexspec.schema.catalog import ASSET_PLUGINS, PLUGINS

    lines = ["terms (names for observation.terms, reward.<term>.term, success.signal; [package]):"]
    terms = term_rows()
    width = max(len(t.name) for t in terms)
    for t in terms:
        params = f" (params: {', '.join(f'{k}: {v}' for k, v in t.params.items())})" if t.params else ""
        lines.append(f"  {t.field:<20} {t.name:<{width}}  [{t.package}]   # {t.doc}{params}")
    for a in ASSET_PLUGINS.assets:  # object types of the installed asset plugins (the built-in ones: the fields)
        params = f" (params: {', '.join(f'{k}: {v}' for k, v in a.params.items())})" if a.params else ""
        lines.append(f"  {'object.type':<20} {a.name:<{width}}  [{a.plugin.package}]   # {a.doc}{params}")
    return lines + [f"  refused: {line}" for line in (*PLUGINS.problems, *ASSET_PLUGINS.problems)]


def render_text(groups: list[GroupRow], rows: list[FieldRow]) -> str:
    """Groups, the term names, then fields as aligned columns; the description follows on the same line after
    ``#``."""
    lines = ["config groups (GROUP=OPTION; * the spec's choice):"]
    for g in groups:
        options = " | ".join(f"*{o}" if o == g.current else o for o in g.options)
        note = "   (dexspec run -m; presets in docs/ablations.md)" if g.group == "hydra/launcher" else ""
        note = note or ("" if g.current else "   (not in the defaults list: +GROUP=OPTION)")
        lines.append(f"  {g.group}=  {options}{note}")
    lines += ["", *render_terms()]
    lines += ["", "fields (KEY=VALUE; a field need not appear in the YAML to be set):"]
    header = FieldRow("field", "type", "unit", "default", "current", "")
    table = [header, *rows]
    widths = [min(max(len(getattr(r, c)) for r in table), cap) for c, cap in _COLUMNS]
    for r in table:
        cells = [getattr(r, c).ljust(w) for (c, _), w in zip(_COLUMNS, widths, strict=True)]
        text = "  " + "  ".join(cells).rstrip()
        lines.append(f"{text}   # {r.description}" if r.description else text)
    return "\n".join(lines) + "\n"


_COLUMNS = (("path", 40), ("type", 34), ("unit", 16), ("default", 22), ("current", 30))
