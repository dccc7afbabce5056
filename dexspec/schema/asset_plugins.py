"""Asset plugins: installed packages that add object types through the ``dexspec.assets`` entry points.

The same discovery as term plugins (``schema/plugins.py``: one pass over the ``entry_points.txt`` files on
``sys.path``, nothing of the plugin imported), in a sibling group whose entries read ``object.NAME = MODULE``: the
type name a spec writes (``object: {type: NAME, params: {...}}``) and the module whose ``build(spec)`` returns the
object's ``ObjectParts`` (``dexspec/compile/objects/base.py``). Beside the module ships its facts file,
``<module>_asset.json``: ``{"doc": "...", "params": {PARAM: KIND}}`` with KIND one of ``ASSET_PARAM_KINDS``, which
is what ``dexspec validate`` checks a spec's ``params`` against. The module is imported only when the model is
built (``compile/model.py``, through the catalogue's ``Asset.builder``).

A plugin type named like a built-in type, or by two installed plugins, is refused (one line naming the packages,
``AssetScan.problems``); so is a robot type (robots are MJCF files: ``robot: {type: mjcf}``).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from dexspec.schema.plugins import ASSET_GROUP, ASSET_PARAM_KINDS, Plugin, group_entries, module_file, read_json_facts

_ENTRY_NAME = re.compile(r"^(?P<kind>[a-z]+)\.(?P<name>[a-z][a-z0-9_]*)$")


@dataclass(frozen=True)
class AssetPlugin:
    """One accepted object type of an installed distribution, as its metadata and facts file declare it."""

    plugin: Plugin
    kind: str  # "object"
    name: str  # the type name a spec writes
    doc: str
    params: dict[str, str] = field(default_factory=dict, hash=False)  # param -> one of ASSET_PARAM_KINDS


@dataclass
class AssetScan:
    """What the installed asset plugins add, and the refusals (one line each)."""

    assets: list[AssetPlugin] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    installed: list[str] = field(default_factory=list)  # "package version: object NAME" of every entry found
    refused: dict[tuple[str, str], str] = field(default_factory=dict)  # (kind, name) -> why


def asset_facts_path(module: str) -> Path | None:
    """Where the facts file of ``module`` is: ``<name>_asset.json`` in the folder holding the module."""
    file = module_file(module)
    if file is None:
        return None
    folder = file.parent.parent if file.name == "__init__.py" else file.parent
    return folder / f"{module.rsplit('.', 1)[-1]}_asset.json"


def check_asset_facts(raw: object) -> str | None:
    """Why ``raw`` (a parsed ``_asset.json``) is not one, or None."""
    if not isinstance(raw, dict) or not isinstance(raw.get("doc"), str) or not set(raw) <= {"doc", "params"}:
        return "expected an object with a 'doc' string and optionally 'params'"
    params = raw.get("params", {})
    if not isinstance(params, dict) or any(
        not (isinstance(k, str) and k.isidentifier()) or v not in ASSET_PARAM_KINDS for k, v in params.items()
    ):
        return f"'params' maps each param name to one of {', '.join(ASSET_PARAM_KINDS)}"
    return None


def _read(module: str) -> tuple[dict | None, str]:
    path = asset_facts_path(module)
    if path is None or not path.is_file():
        where = f"looked for {path}" if path is not None else f"module '{module}' not found"
        return None, f"no facts file ({where}); ship <module>_asset.json beside the module"
    return read_json_facts(path, check_asset_facts)


def scan_assets(builtin: Mapping[str, Iterable[str]], found: list[tuple[Plugin, str]] | None = None) -> AssetScan:
    """Accept the installed object types whose entry and facts are well formed and whose names clash with nothing.

    ``builtin``: kind -> the built-in type names; ``found``: (plugin, entry point name) pairs, default the installed
    ``dexspec.assets`` entries."""
    result = AssetScan()
    entries = group_entries(ASSET_GROUP) if found is None else found
    candidates: list[AssetPlugin] = []
    for plugin, entry in sorted(entries, key=lambda e: (e[0].package, e[1])):
        where = f"plugin {plugin.label} ({ASSET_GROUP} entry point '{entry} = {plugin.module}')"
        result.installed.append(f"{plugin.label}: {entry.replace('.', ' ', 1)}")
        match = _ENTRY_NAME.match(entry)
        if match is None:
            result.problems.append(f"{where} refused: the entry point's name must read object.NAME (lower case)")
            continue
        kind, name = match["kind"], match["name"]
        if kind != "object":
            why = "only object types can come from a plugin (a robot is an MJCF file: robot: {type: mjcf})"
            result.problems.append(f"{where} refused: {why}")
            result.refused[(kind, name)] = f"{where} refused: {why}"
            continue
        raw, why = _read(plugin.module)
        if raw is None:
            result.problems.append(f"{where} refused: {why}")
            result.refused[(kind, name)] = f"{where} refused: {why}"
            continue
        candidates.append(AssetPlugin(plugin, kind, name, raw["doc"], dict(raw.get("params", {}))))
    claims: dict[tuple[str, str], list[AssetPlugin]] = {}
    for asset in candidates:
        claims.setdefault((asset.kind, asset.name), []).append(asset)
    for (kind, name), who in claims.items():
        if name in set(builtin.get(kind, ())):
            line = (
                f"plugin {who[0].plugin.label} refused: its {kind} type '{name}' is built into dexspec (both "
                f"packages dexspec and {who[0].plugin.package} declare it; rename the plugin's type)"
            )
        elif len(who) > 1:
            labels = " and ".join(a.plugin.label for a in who)
            line = f"plugins {labels} refused: both declare the {kind} type '{name}' (uninstall one or rename it)"
        else:
            result.assets.append(who[0])
            continue
        result.problems.append(line)
        result.refused[(kind, name)] = line
    return result
