"""A validated spec written back as YAML, with units in their canonical form (``180deg``, ``10Hz``).

`dexspec show` prints this; it loads back to an identical `Spec` (angles are written in degrees only when the
degree string reads back to the same float, otherwise as bare radians).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel

from dexspec.schema import catalog
from dexspec.schema.models import Goal, Observation, Range, RewardTerm
from dexspec.schema.units import format_angle_exact, format_frequency, parse_angle, parse_frequency


def _formatter(model: type[BaseModel], field: str) -> Any:
    info = model.model_fields[field]
    for meta in info.metadata:
        func = getattr(meta, "func", None)
        if func is parse_angle:
            return format_angle_exact
        if func is parse_frequency:
            return format_frequency
    return None


def to_plain(value: Any) -> Any:
    """Plain YAML-ready data: mappings, lists, scalars; quantities with units; ranges as ``[low, high]``."""
    if isinstance(value, Range):
        fmt = _formatter(type(value), "low")
        ends = [value.low, value.high]
        return [fmt(v) if fmt else v for v in ends]
    if isinstance(value, RewardTerm):
        kinds = catalog.REWARD_TERMS[value.term].params
        params = {
            k: (format_angle_exact(v) if kinds.get(k) == "angle" and not isinstance(v, str) else v)  # parsed: a float
            for k, v in value.params.items()
        }
        out: dict[str, Any] = {"term": value.term, "weight": value.weight}
        if params:
            out["params"] = params
        return out
    if isinstance(value, Observation):
        return {"terms": list(value.names), "noise": value.noise}
    if isinstance(value, Goal):  # the unused goal forms left out: a goal is given once (see Goal._one_goal)
        out = {name: to_plain(v) for name, v in value.model_dump(exclude_none=True).items()}
        given = {name: getattr(value, name) for name in out}
        return {
            name: format_angle_exact(v)
            if name == "angle"
            else [format_angle_exact(a) for a in v]  # euler: degrees as every angle
            if name == "euler"
            else to_plain(v)
            for name, v in given.items()
        }
    if isinstance(value, BaseModel):
        out = {}
        for name in type(value).model_fields:
            item = getattr(value, name)
            fmt = _formatter(type(value), name)
            out[name] = fmt(item) if fmt and isinstance(item, float) else to_plain(item)
        return out
    if isinstance(value, dict):
        return {k: to_plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_plain(v) for v in value]
    return value


def spec_yaml(spec: BaseModel) -> str:
    """The whole spec as block YAML, fields in schema order, short lists inline."""
    import yaml

    class _Dumper(yaml.SafeDumper):
        pass

    def _list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
        flow = all(not isinstance(v, dict | list) for v in data)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)

    _Dumper.add_representer(list, _list)
    return yaml.dump(to_plain(spec), Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=110)
