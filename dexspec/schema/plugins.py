"""Term plugins: installed packages that add reward and observation terms through the ``dexspec.terms`` entry points.

The spec language must not import a plugin (it would import numpy, and ``dexspec validate`` must stay fast), so
it reads two static things: the entry point from the installed package's metadata (``importlib.metadata``), and
the facts file the plugin ships beside its term module, ``<module>_vocabulary.json`` (the same JSON form as
``dexspec/schema/vocabulary.json``, written by ``python -m dexspec.core.terms.vocabulary --plugin MODULE``). The
module itself is imported only by ``dexspec.core.terms.plugins`` when a task is built, which checks that what it
declares is what its facts file says.

A plugin is refused whole (none of its terms is known) when a term name it declares is built in or declared by
another installed plugin, or when its facts file is missing or malformed; each refusal is one line naming the
packages (``PluginScan.problems``): ``dexspec validate`` warns of it on every spec, and a spec that uses a term of
a refused plugin gets the line as the error of that term.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

GROUP = "dexspec.terms"
ASSET_GROUP = "dexspec.assets"  # object types: entry point ``object.NAME = MODULE`` (module with ``build(spec)``)
ASSET_PARAM_KINDS = ("angle", "length", "float", "int")
KINDS = ("reward", "observation")  # what a plugin may declare (success signals stay built in)
PARAM_KINDS = ("angle", "float", "int", "joint", "site", "body")
SIZES = ("joints", "action")
MAX_FACTS_BYTES = 1_000_000  # a facts file is a few kB; anything larger is not one


@dataclass(frozen=True)
class Plugin:
    """One ``dexspec.terms`` entry point of an installed distribution."""

    package: str  # the distribution's name, as pip knows it
    version: str
    module: str  # the entry point's value: the module that declares the terms
    facts_file: Path | None = None

    @property
    def label(self) -> str:
        return f"{self.package} {self.version}"


@dataclass
class PluginScan:
    """What the installed plugins add: accepted plugins, their terms' raw facts by kind, and the refusals."""

    plugins: list[Plugin] = field(default_factory=list)  # accepted ones
    terms: dict[str, dict[str, dict]] = field(default_factory=lambda: {k: {} for k in KINDS})
    owners: dict[tuple[str, str], Plugin] = field(default_factory=dict)  # (kind, name) -> the plugin declaring it
    problems: list[str] = field(default_factory=list)
    installed: list[str] = field(default_factory=list)  # every plugin found, accepted or not ("package version")
    refused: dict[tuple[str, str], str] = field(default_factory=dict)  # (kind, name) of a refused plugin -> why


def _candidates() -> Iterator[Path]:
    """The ``.dist-info`` / ``.egg-info`` folders on ``sys.path`` whose ``entry_points.txt`` names the group.

    ``importlib.metadata.entry_points(group=...)`` builds a distribution object and parses the entry points of every
    installed package (20-50 ms with this environment's 160, on every `dexspec validate`); a substring test of each
    file is a few ms, and only the few that pass are read by ``importlib.metadata`` itself."""
    for entry in sys.path:
        try:
            folder = os.scandir(entry or ".")
        except OSError:
            continue
        with folder:
            for item in folder:
                if not item.name.endswith((".dist-info", ".egg-info")):
                    continue
                try:
                    with open(os.path.join(item.path, "entry_points.txt"), encoding="utf-8") as f:
                        text = f.read(MAX_FACTS_BYTES)
                except (OSError, UnicodeDecodeError):
                    continue
                if f"[{GROUP}]" in text or f"[{ASSET_GROUP}]" in text:
                    yield Path(item.path)


def group_entries(group: str) -> list[tuple[Plugin, str]]:
    """The installed entry points of ``group``, each as (its plugin, the entry point's name). As
    ``importlib.metadata``: a package found twice on ``sys.path`` counts where it is found first."""
    found, seen = [], set()
    for path in _candidates():
        dist = metadata.PathDistribution(path)
        name = str(dist.metadata["Name"] or path.name.split("-")[0])
        key = re.sub(r"[-_.]+", "-", name).lower()
        if key in seen:
            continue
        seen.add(key)
        for ep in dist.entry_points.select(group=group):
            found.append((Plugin(name, str(dist.version), ep.value.split(":")[0].strip()), ep.name))
    return found


def entry_points() -> list[Plugin]:
    """The installed ``dexspec.terms`` entry points, sorted by package then module (a stable order)."""
    return sorted({p for p, _ in group_entries(GROUP)}, key=lambda p: (p.package, p.module))


def module_file(module: str) -> Path | None:
    """The file (or package folder) of ``module`` found without importing it or its parents: the top-level
    package is located by its finder (which runs none of its code), the rest by name inside its folders."""
    parts = module.split(".")
    try:
        spec = importlib.util.find_spec(parts[0])
    except (ImportError, ValueError):
        return None
    if spec is None:
        return None
    if len(parts) == 1:
        return Path(spec.origin) if spec.origin and spec.origin not in ("built-in", "frozen") else None
    folders = [Path(p) for p in (spec.submodule_search_locations or [])]
    for i, part in enumerate(parts[1:], start=1):
        last = i == len(parts) - 1
        nxt = [f / part for f in folders if (f / part).is_dir()]
        if last:
            files = [f / f"{part}.py" for f in folders if (f / f"{part}.py").is_file()]
            return files[0] if files else (nxt[0] / "__init__.py" if nxt else None)
        folders = nxt
    return None


def facts_path(module: str) -> Path | None:
    """Where the facts file of ``module`` is: ``<name>_vocabulary.json`` in the folder holding the module."""
    file = module_file(module)
    if file is None:
        return None
    name = module.rsplit(".", 1)[-1]
    folder = file.parent.parent if file.name == "__init__.py" else file.parent
    return folder / f"{name}_vocabulary.json"


def check_facts(raw: object) -> str | None:
    """Why ``raw`` (a parsed facts file) is not one, or None: ``{"reward": {NAME: {"doc": ..., "params": {P: KIND},
    "needs_any": [...], "sites": [...]}}, "observation": {NAME: {..., "size": N | "joints" | "action"}}}``."""
    if not isinstance(raw, dict) or not set(raw) <= set(KINDS):
        return f"expected an object with keys {' and/or '.join(KINDS)}"
    for kind, terms in raw.items():
        if not isinstance(terms, dict):
            return f"'{kind}' must map term names to their facts"
        for name, facts in terms.items():
            where = f"{kind}.{name}"
            if not (isinstance(name, str) and name.isidentifier()):
                return f"{where}: a term name is a Python identifier"
            if not isinstance(facts, dict) or not isinstance(facts.get("doc"), str):
                return f"{where}: needs a 'doc' string"
            params = facts.get("params", {})
            if not isinstance(params, dict) or any(k not in PARAM_KINDS for k in params.values()):
                return f"{where}: 'params' maps each param to one of {', '.join(PARAM_KINDS)}"
            for key in ("needs_any", "sites"):
                value = facts.get(key, [])
                if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
                    return f"{where}: '{key}' must be a list of names"
            size = facts.get("size", 1)
            if not ((isinstance(size, int) and not isinstance(size, bool) and size >= 1) or size in SIZES):
                return f"{where}: 'size' must be a positive int or one of {', '.join(SIZES)}"
    return None


def read_facts(plugin: Plugin) -> tuple[dict | None, str]:
    """The plugin's parsed, checked facts, or None and why not."""
    path = plugin.facts_file
    if path is None or not path.is_file():
        where = f" (looked for {path})" if path is not None else f" (module '{plugin.module}' not found)"
        return None, f"no facts file{where}; write it with `python -m dexspec.core.terms.vocabulary --plugin MODULE`"
    return read_json_facts(path, check_facts)


def read_json_facts(path: Path, check: Callable[[object], str | None]) -> tuple[dict | None, str]:
    """A plugin's facts file (terms' or an asset's), bounded in size, parsed and checked by ``check``: the dict, or
    None and one line saying why. Plugin code is never imported for it."""
    try:
        if path.stat().st_size > MAX_FACTS_BYTES:
            return None, f"facts file {path} is larger than {MAX_FACTS_BYTES} bytes"
        raw = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return None, f"facts file {path} is not readable JSON ({exc})"
    problem = check(raw)
    return (None, f"facts file {path}: {problem}") if problem else (raw, "")


def scan(builtin: Mapping[str, Iterable[str]], plugins: list[Plugin] | None = None) -> PluginScan:
    """Accept the installed plugins whose facts are readable and whose names clash with nothing.

    ``builtin``: kind -> the built-in term names of that kind. Two plugins declaring one name are both refused (the
    name would mean two functions); a plugin declaring a built-in name is refused and the built-in term stays.
    """
    result = PluginScan()
    found = entry_points() if plugins is None else plugins
    readable: list[tuple[Plugin, dict]] = []
    for p in found:
        p = Plugin(p.package, p.version, p.module, p.facts_file or facts_path(p.module))
        result.installed.append(p.label)
        raw, why = read_facts(p)
        if raw is None:
            result.problems.append(f"plugin {p.label} (dexspec.terms entry point '{p.module}') refused: {why}")
        else:
            readable.append((p, raw))
    claims: dict[tuple[str, str], list[Plugin]] = {}
    for p, raw in readable:
        for kind, terms in raw.items():
            for name in terms:
                claims.setdefault((kind, name), []).append(p)
    refused: dict[Plugin, str] = {}
    for (kind, name), who in claims.items():
        if name in set(builtin.get(kind, ())):
            for p in who:
                line = (
                    f"plugin {p.label} refused: its {kind} term '{name}' is also built into dexspec "
                    f"(both packages dexspec and {p.package} declare it; rename the plugin's term)"
                )
                result.problems.append(line)
                refused.setdefault(p, line)
        elif len(who) > 1:
            labels = " and ".join(p.label for p in who)
            line = f"plugins {labels} refused: both declare the {kind} term '{name}' (uninstall one or rename it)"
            result.problems.append(line)
            for p in who:
                refused.setdefault(p, line)
    for p, raw in readable:
        if p in refused:
            for kind, terms in raw.items():
                for name in terms:
                    result.refused.setdefault((kind, name), refused[p])
            continue
        result.plugins.append(p)
        for kind, terms in raw.items():
            for name, facts in terms.items():
                result.terms[kind][name] = facts
                result.owners[(kind, name)] = p
    return result
