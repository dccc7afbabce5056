"""The JSON Schema of a spec, for editors (YAML language server) and for other tools.

Pydantic's schema is adjusted where the YAML accepts more than the model's canonical form: quantities with units
(``180deg``, see ``units.py``), ranges as ``[low, high]``, observation terms as bare names; term names are enums so
an editor completes them. ``editor=True`` describes a spec *file* rather than a composed spec: it allows the Hydra
``defaults:`` list and requires nothing, since any field may come from an included file.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from dexspec.schema import catalog
from dexspec.schema.models import Spec
from dexspec.schema.units import _ANGLE_SCHEMA, _DURATION_SCHEMA, _FREQUENCY_SCHEMA

SCHEMA_ID = "urn:dexspec:schema:spec"


def _enum(names: dict[str, catalog.TermInfo]) -> dict[str, Any]:
    return {"type": "string", "enum": list(names)}


def _walk(node: Any, visit: Callable[[dict], None]) -> None:
    """Call ``visit`` on every mapping of a JSON schema, depth first."""
    if isinstance(node, dict):
        visit(node)
        for value in node.values():
            _walk(value, visit)
    elif isinstance(node, list):
        for value in node:
            _walk(value, visit)


def _one_of_as_any_of(node: dict) -> None:
    """The robot and object sections are unions chosen by ``type``; a partial file (editor mode, or a section
    without ``type``) may fit several members, which ``oneOf`` would call an error."""
    if "oneOf" in node:
        node["anyOf"] = node.pop("oneOf")


def _drop_required(node: dict) -> None:
    node.pop("required", None)


def _unit_hints(node: Any) -> None:
    """Field descriptions replace the quantity's own one; add the accepted units back (editors show it)."""
    if isinstance(node, dict):
        for alt in node.get("anyOf", []):
            hint = _UNIT_HINTS.get(alt.get("pattern", "")) if isinstance(alt, dict) else None
            if hint and hint not in node.get("description", ""):
                node["description"] = f"{node['description']} ({hint})" if node.get("description") else hint
        for value in node.values():
            _unit_hints(value)
    elif isinstance(node, list):
        for value in node:
            _unit_hints(value)


_UNIT_HINTS = {s["anyOf"][1]["pattern"]: s["description"] for s in (_ANGLE_SCHEMA, _DURATION_SCHEMA, _FREQUENCY_SCHEMA)}


def spec_json_schema(editor: bool = False, section: str | None = None) -> dict[str, Any]:
    """JSON Schema (draft 2020-12) of `Spec`; see the module docstring for ``editor``. ``section`` (e.g.
    ``reward``, ``action``) gives the schema of one top-level field, for config-group files such as
    ``specs/reward/r1.yaml``."""
    schema = Spec.model_json_schema()
    defs = schema["$defs"]
    term = defs["ObservationTerm"]
    term["properties"]["name"] = {**_enum(catalog.OBSERVATION_TERMS), "title": "Name"}
    defs["ObservationTerm"] = {"anyOf": [_enum(catalog.OBSERVATION_TERMS), term]}
    defs["RewardTerm"]["properties"]["term"] = {**_enum(catalog.REWARD_TERMS), "title": "Term"}
    defs["Success"]["properties"]["signal"] = {
        **_enum(catalog.SUCCESS_SIGNALS),
        "title": "Signal",
        "default": defs["Success"]["properties"]["signal"].get("default"),
    }
    _unit_hints(schema)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = SCHEMA_ID
    if editor:
        schema["properties"]["defaults"] = {
            "type": "array",
            "description": "Hydra defaults list: other specs (valve_npg), config groups ({reward: r3}), _self_",
            "items": {
                "anyOf": [
                    {"type": "string"},
                    {"type": "object", "additionalProperties": {"type": ["string", "null", "array"]}},
                ]
            },
        }
        _walk(schema, _drop_required)
    _walk(schema, _one_of_as_any_of)
    if section is not None:
        if section not in schema["properties"]:
            raise KeyError(section)
        sub = dict(schema["properties"][section])
        sub.pop("default", None)
        schema = {"$schema": schema["$schema"], "$id": f"urn:dexspec:schema:{section}", **sub, "$defs": defs}
    return schema
